//! Reading VNN-LIB properties (the subset VNN-COMP uses): `(declare-const X_i Real)` and
//! `(declare-const Y_j Real)`, and `(assert F)` where `F` is an `and`/`or` of linear
//! comparisons (`<=`, `>=`, `<`, `>`) between sums of constants and variables (`+`, `-`, `*`
//! by a constant). Comments run from `;` to the end of the line.
//!
//! A property is satisfied ("sat") when some input makes every assertion true. The assertions
//! are brought to disjunctive normal form: each disjunct is an input box (its comparisons on
//! the `X_i` must be bounds) and a conjunction of linear constraints on the `Y_j`. Strict and
//! non-strict comparisons are read alike (their difference is a set of measure zero; an
//! `unsat` proof covers both).

use super::InputBox;
use std::fmt;

/// What the property asks: is some disjunct satisfiable?
#[derive(Clone, Debug, PartialEq)]
pub struct Property {
    pub n_inputs: usize,
    pub n_outputs: usize,
    pub disjuncts: Vec<Disjunct>,
}

/// One disjunct: inputs in `bx` and every constraint `coef · y + constant <= 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct Disjunct {
    pub bx: InputBox,
    pub constraints: Vec<Constraint>,
}

/// `coef · y + constant <= 0` over the outputs `y`.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    pub coef: Vec<f64>,
    pub constant: f64,
}

impl Constraint {
    /// `coef · y + constant` (the constraint holds when this is `<= 0`).
    pub fn value(&self, y: &[f64]) -> f64 {
        self.constant + self.coef.iter().zip(y).map(|(c, v)| c * v).sum::<f64>()
    }
}

/// A property file that cannot be read: where and why.
#[derive(Clone, Debug, PartialEq)]
pub struct VnnlibError {
    pub line: usize,
    pub col: usize,
    pub msg: String,
}

impl fmt::Display for VnnlibError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "line {}, column {}: {}", self.line, self.col, self.msg)
    }
}

/// Most disjuncts the normal form may have (a product of `or`s grows fast).
pub const MAX_DISJUNCTS: usize = 100_000;
/// Deepest nesting of parentheses read (the readers recurse over it).
pub const MAX_DEPTH: usize = 200;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Pos {
    line: usize,
    col: usize,
}

fn err(p: Pos, msg: impl Into<String>) -> VnnlibError {
    VnnlibError { line: p.line, col: p.col, msg: msg.into() }
}

/// An s-expression with the position it starts at.
#[derive(Clone, Debug)]
enum Sexp {
    Atom(String, Pos),
    List(Vec<Sexp>, Pos),
}

impl Sexp {
    fn pos(&self) -> Pos {
        match self {
            Sexp::Atom(_, p) | Sexp::List(_, p) => *p,
        }
    }
}

/// The file's top-level s-expressions.
fn parse_sexps(text: &str) -> Result<Vec<Sexp>, VnnlibError> {
    let mut stack: Vec<(Vec<Sexp>, Pos)> = Vec::new();
    let mut top = Vec::new();
    let (mut line, mut col) = (1usize, 1usize);
    let mut chars = text.chars().peekable();
    while let Some(&c) = chars.peek() {
        let here = Pos { line, col };
        match c {
            ';' => {
                while let Some(&c) = chars.peek() {
                    if c == '\n' {
                        break;
                    }
                    chars.next();
                    col += 1;
                }
            }
            '\n' => {
                chars.next();
                line += 1;
                col = 1;
            }
            c if c.is_whitespace() => {
                chars.next();
                col += 1;
            }
            '(' => {
                chars.next();
                col += 1;
                if stack.len() >= MAX_DEPTH {
                    return Err(err(here, format!("parentheses nested deeper than {MAX_DEPTH}")));
                }
                stack.push((Vec::new(), here));
            }
            ')' => {
                chars.next();
                col += 1;
                let (items, start) = stack.pop().ok_or_else(|| err(here, "')' closes nothing"))?;
                let e = Sexp::List(items, start);
                match stack.last_mut() {
                    Some((parent, _)) => parent.push(e),
                    None => top.push(e),
                }
            }
            _ => {
                let mut s = String::new();
                while let Some(&c) = chars.peek() {
                    if c.is_whitespace() || c == '(' || c == ')' || c == ';' {
                        break;
                    }
                    s.push(c);
                    chars.next();
                    col += 1;
                }
                let e = Sexp::Atom(s, here);
                match stack.last_mut() {
                    Some((parent, _)) => parent.push(e),
                    None => return Err(err(here, "a bare atom outside any (...) form")),
                }
            }
        }
    }
    if let Some((_, start)) = stack.last() {
        return Err(err(*start, "this '(' is never closed"));
    }
    Ok(top)
}

/// A variable: input `X_i` or output `Y_j`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Var {
    X(usize),
    Y(usize),
}

fn variable(name: &str) -> Option<Var> {
    let (kind, idx) = name.split_once('_')?;
    let i: usize = idx.parse().ok().filter(|_| idx.chars().all(|c| c.is_ascii_digit()))?;
    match kind {
        "X" => Some(Var::X(i)),
        "Y" => Some(Var::Y(i)),
        _ => None,
    }
}

/// A linear expression `Σ x_i X_i + Σ y_j Y_j + c`.
#[derive(Clone, Debug)]
struct Lin {
    x: Vec<f64>,
    y: Vec<f64>,
    c: f64,
}

/// A comparison `lin <= 0` and where it was written.
#[derive(Clone, Debug)]
struct Atom {
    lin: Lin,
    pos: Pos,
}

struct Reader {
    n_x: usize,
    n_y: usize,
}

impl Reader {
    fn lin(&self, e: &Sexp) -> Result<Lin, VnnlibError> {
        let zero = || Lin { x: vec![0.0; self.n_x], y: vec![0.0; self.n_y], c: 0.0 };
        match e {
            Sexp::Atom(s, p) => {
                if let Some(v) = variable(s) {
                    let mut l = zero();
                    match v {
                        Var::X(i) if i < self.n_x => l.x[i] = 1.0,
                        Var::Y(j) if j < self.n_y => l.y[j] = 1.0,
                        Var::X(_) | Var::Y(_) => return Err(err(*p, format!("{s} is not declared"))),
                    }
                    return Ok(l);
                }
                let v: f64 =
                    s.parse().map_err(|_| err(*p, format!("'{s}' is neither a number nor a declared X_i / Y_j")))?;
                if !v.is_finite() {
                    return Err(err(*p, format!("'{s}' is not a finite number")));
                }
                Ok(Lin { c: v, ..zero() })
            }
            Sexp::List(items, p) => {
                let (head, args) = match items.split_first() {
                    Some((Sexp::Atom(h, _), rest)) => (h.as_str(), rest),
                    _ => return Err(err(*p, "expected (+ ...), (- ...) or (* ...)")),
                };
                let terms = args.iter().map(|a| self.lin(a)).collect::<Result<Vec<_>, _>>()?;
                let add = |a: &mut Lin, b: &Lin, s: f64| {
                    a.x.iter_mut().zip(&b.x).for_each(|(p, q)| *p += s * q);
                    a.y.iter_mut().zip(&b.y).for_each(|(p, q)| *p += s * q);
                    a.c += s * b.c;
                };
                match (head, terms.as_slice()) {
                    ("+", [_, ..]) => {
                        let mut out = zero();
                        terms.iter().for_each(|t| add(&mut out, t, 1.0));
                        Ok(out)
                    }
                    ("-", [only]) => {
                        let mut out = zero();
                        add(&mut out, only, -1.0);
                        Ok(out)
                    }
                    ("-", [first, rest @ ..]) => {
                        let mut out = first.clone();
                        rest.iter().for_each(|t| add(&mut out, t, -1.0));
                        Ok(out)
                    }
                    ("*", [_, ..]) => {
                        let mut out: Option<Lin> = None;
                        let mut scale = 1.0;
                        for (t, a) in terms.iter().zip(args) {
                            let constant = t.x.iter().chain(&t.y).all(|v| *v == 0.0);
                            match (constant, &out) {
                                (true, _) => scale *= t.c,
                                (false, None) => out = Some(t.clone()),
                                (false, Some(_)) => {
                                    return Err(err(a.pos(), "a product of two variables is not linear"))
                                }
                            }
                        }
                        let mut o = out.unwrap_or_else(|| Lin { c: 1.0, ..zero() });
                        o.x.iter_mut().chain(o.y.iter_mut()).for_each(|v| *v *= scale);
                        o.c *= scale;
                        Ok(o)
                    }
                    (h, _) => Err(err(*p, format!("'{h}' is not a linear term (+, - and * are)"))),
                }
            }
        }
    }

    /// `f` in disjunctive normal form: a list of conjunctions of atoms.
    fn dnf(&self, f: &Sexp) -> Result<Vec<Vec<Atom>>, VnnlibError> {
        let Sexp::List(items, p) = f else {
            return Err(err(f.pos(), "expected a formula (and ...), (or ...) or a comparison"));
        };
        let head = match items.first() {
            Some(Sexp::Atom(h, _)) => h.as_str(),
            _ => return Err(err(*p, "expected a formula (and ...), (or ...) or a comparison")),
        };
        let args = &items[1..];
        match head {
            "and" => {
                let mut acc: Vec<Vec<Atom>> = vec![Vec::new()];
                for a in args {
                    let d = self.dnf(a)?;
                    if acc.len().saturating_mul(d.len()) > MAX_DISJUNCTS {
                        return Err(err(*p, format!("the property has more than {MAX_DISJUNCTS} disjuncts")));
                    }
                    acc =
                        acc.iter().flat_map(|c| d.iter().map(move |e| c.iter().chain(e).cloned().collect())).collect();
                }
                Ok(acc)
            }
            "or" => {
                let mut out = Vec::new();
                for a in args {
                    out.extend(self.dnf(a)?);
                    if out.len() > MAX_DISJUNCTS {
                        return Err(err(*p, format!("the property has more than {MAX_DISJUNCTS} disjuncts")));
                    }
                }
                Ok(out)
            }
            "<=" | "<" | ">=" | ">" => {
                let [a, b] = args else {
                    return Err(err(*p, format!("({head} a b) compares exactly two terms")));
                };
                let (a, b) = (self.lin(a)?, self.lin(b)?);
                // a <= b  <=>  a - b <= 0
                let (lo, hi) = if head.starts_with('<') { (a, b) } else { (b, a) };
                let lin = Lin {
                    x: lo.x.iter().zip(&hi.x).map(|(p, q)| p - q).collect(),
                    y: lo.y.iter().zip(&hi.y).map(|(p, q)| p - q).collect(),
                    c: lo.c - hi.c,
                };
                Ok(vec![vec![Atom { lin, pos: *p }]])
            }
            other => Err(err(*p, format!("'{other}' is not read (and, or, <=, >=, <, > are)"))),
        }
    }
}

/// Parse a VNN-LIB property.
pub fn parse(text: &str) -> Result<Property, VnnlibError> {
    let forms = parse_sexps(text)?;
    let (mut xs, mut ys): (Vec<(usize, Pos)>, Vec<(usize, Pos)>) = (Vec::new(), Vec::new());
    let mut asserts = Vec::new();
    for f in &forms {
        let Sexp::List(items, p) = f else { unreachable!("top-level atoms are rejected") };
        match items.first() {
            Some(Sexp::Atom(h, _)) if h == "declare-const" => {
                let (name, ty) = match &items[1..] {
                    [Sexp::Atom(n, np), Sexp::Atom(t, tp)] => ((n, np), (t, tp)),
                    _ => return Err(err(*p, "expected (declare-const NAME Real)")),
                };
                if ty.0 != "Real" {
                    return Err(err(*ty.1, format!("type '{}' is not read (Real is)", ty.0)));
                }
                match variable(name.0) {
                    Some(Var::X(i)) => xs.push((i, *name.1)),
                    Some(Var::Y(j)) => ys.push((j, *name.1)),
                    None => return Err(err(*name.1, format!("'{}' is not a VNN-LIB variable (X_i or Y_j)", name.0))),
                }
            }
            Some(Sexp::Atom(h, _)) if h == "assert" => match &items[1..] {
                [one] => asserts.push(one),
                _ => return Err(err(*p, "expected (assert FORMULA)")),
            },
            Some(Sexp::Atom(h, hp)) => {
                return Err(err(*hp, format!("'{h}' is not read (declare-const and assert are)")))
            }
            _ => return Err(err(*p, "expected (declare-const ...) or (assert ...)")),
        }
    }
    let count = |v: &mut Vec<(usize, Pos)>, kind: &str| -> Result<usize, VnnlibError> {
        v.sort_by_key(|(i, _)| *i);
        for (k, (i, p)) in v.iter().enumerate() {
            if *i != k {
                let what = if *i < k { "declared twice" } else { "declared but an earlier index is not" };
                return Err(err(*p, format!("{kind}_{i} is {what} (declare {kind}_0 ... {kind}_n-1)")));
            }
        }
        Ok(v.len())
    };
    let (n_x, n_y) = (count(&mut xs, "X")?, count(&mut ys, "Y")?);
    if n_x == 0 || n_y == 0 {
        return Err(VnnlibError { line: 1, col: 1, msg: "the property declares no X_i or no Y_j".into() });
    }
    let r = Reader { n_x, n_y };
    let mut acc: Vec<Vec<Atom>> = vec![Vec::new()];
    for a in &asserts {
        let d = r.dnf(a)?;
        if acc.len().saturating_mul(d.len()) > MAX_DISJUNCTS {
            return Err(err(a.pos(), format!("the property has more than {MAX_DISJUNCTS} disjuncts")));
        }
        acc = acc.iter().flat_map(|c| d.iter().map(move |e| c.iter().chain(e).cloned().collect())).collect();
    }
    let mut disjuncts = Vec::new();
    for atoms in acc {
        if let Some(d) = disjunct(&atoms, n_x)? {
            disjuncts.push(d);
        }
    }
    Ok(Property { n_inputs: n_x, n_outputs: n_y, disjuncts })
}

/// A conjunction of atoms as a box and output constraints; `None` when it is empty (an input
/// with lo > hi, or a false constant comparison).
fn disjunct(atoms: &[Atom], n_x: usize) -> Result<Option<Disjunct>, VnnlibError> {
    let mut lo = vec![f64::NEG_INFINITY; n_x];
    let mut hi = vec![f64::INFINITY; n_x];
    let mut constraints = Vec::new();
    let mut empty = false;
    for a in atoms {
        let l = &a.lin;
        let xs: Vec<usize> = (0..n_x).filter(|i| l.x[*i] != 0.0).collect();
        let has_y = l.y.iter().any(|v| *v != 0.0);
        match (xs.as_slice(), has_y) {
            ([], false) => empty |= l.c > 0.0,
            ([], true) => constraints.push(Constraint { coef: l.y.clone(), constant: l.c }),
            ([i], false) => {
                // x_i * k + c <= 0
                let (k, c) = (l.x[*i], l.c);
                let bound = -c / k;
                if k > 0.0 {
                    hi[*i] = hi[*i].min(bound);
                } else {
                    lo[*i] = lo[*i].max(bound);
                }
            }
            (_, false) => {
                return Err(err(
                    a.pos,
                    "an input constraint over several inputs is not a box bound (only X_i <= c and X_i >= c are read)",
                ))
            }
            (_, true) => return Err(err(a.pos, "a comparison that mixes inputs and outputs is not read")),
        }
    }
    for i in 0..n_x {
        if !lo[i].is_finite() || !hi[i].is_finite() {
            let which = match (lo[i].is_finite(), hi[i].is_finite()) {
                (false, false) => "lower or upper",
                (false, true) => "lower",
                _ => "upper",
            };
            let p = atoms.first().map_or(Pos { line: 1, col: 1 }, |a| a.pos);
            return Err(err(p, format!("X_{i} has no {which} bound (every input needs both)")));
        }
        empty |= lo[i] > hi[i];
    }
    Ok((!empty).then(|| Disjunct { bx: lo.into_iter().zip(hi).collect(), constraints }))
}
