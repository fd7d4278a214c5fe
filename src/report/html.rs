//! A self-contained HTML page: sections of text, tables, images inlined as data URIs, code
//! listings and scripts, with the styling in the page itself.

use base64::Engine;

/// A page under construction.
pub struct Page {
    title: String,
    body: String,
}

/// `s` with HTML's special characters escaped.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// The MIME type of an image file by its extension, if it is one the page inlines.
pub fn image_mime(name: &str) -> Option<&'static str> {
    let lower = name.to_ascii_lowercase();
    [(".png", "image/png"), (".gif", "image/gif"), (".jpg", "image/jpeg"), (".svg", "image/svg+xml")]
        .into_iter()
        .find(|(ext, _)| lower.ends_with(ext))
        .map(|(_, m)| m)
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1100px;padding:0 1em;\
color:#1b1f24;background:#fff}h1{font-size:1.6em}h2{font-size:1.25em;margin-top:2em;border-bottom:1px solid #d0d7de}\
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #d0d7de;padding:.25em .6em;text-align:left}\
th{background:#f6f8fa}img{max-width:100%;height:auto;border:1px solid #d0d7de;margin:.3em 0}\
pre{background:#f6f8fa;padding:.8em;overflow:auto;font-size:.85em}figure{margin:1em 0}figcaption{color:#57606a}\
.note{color:#57606a}";

impl Page {
    pub fn new(title: &str) -> Page {
        Page { title: title.to_string(), body: format!("<h1>{}</h1>\n", escape(title)) }
    }

    /// A section heading.
    pub fn heading(&mut self, text: &str, id: &str) {
        self.body += &format!("<h2 id=\"{}\">{}</h2>\n", escape(id), escape(text));
    }

    /// A paragraph of plain text.
    pub fn paragraph(&mut self, text: &str) {
        self.body += &format!("<p>{}</p>\n", escape(text));
    }

    /// A paragraph in the muted style of a note.
    pub fn note(&mut self, text: &str) {
        self.body += &format!("<p class=\"note\">{}</p>\n", escape(text));
    }

    /// A table: a header row and rows of cells, all plain text.
    pub fn table(&mut self, header: &[&str], rows: &[Vec<String>]) {
        self.body += "<table><tr>";
        for h in header {
            self.body += &format!("<th>{}</th>", escape(h));
        }
        self.body += "</tr>\n";
        for r in rows {
            self.body += "<tr>";
            for c in r {
                self.body += &format!("<td>{}</td>", escape(c));
            }
            self.body += "</tr>\n";
        }
        self.body += "</table>\n";
    }

    /// An image inlined as a data URI, with its caption.
    pub fn image(&mut self, bytes: &[u8], mime: &str, caption: &str) {
        let data = base64::engine::general_purpose::STANDARD.encode(bytes);
        self.body += &format!(
            "<figure><img alt=\"{0}\" src=\"data:{mime};base64,{data}\"><figcaption>{0}</figcaption></figure>\n",
            escape(caption)
        );
    }

    /// A code listing.
    pub fn listing(&mut self, code: &str, caption: &str) {
        self.body += &format!(
            "<figure><pre><code>{}</code></pre><figcaption>{}</figcaption></figure>\n",
            escape(code),
            escape(caption)
        );
    }

    /// Raw HTML the caller built (a viewer's elements), inserted as it is.
    pub fn raw(&mut self, html: &str) {
        self.body += html;
        self.body += "\n";
    }

    /// A script at this point of the page; `</` in it is escaped so that it cannot end the
    /// script element early.
    pub fn script(&mut self, code: &str) {
        self.body += &format!("<script>\n{}\n</script>\n", code.replace("</", "<\\/"));
    }

    /// The whole page.
    pub fn finish(self) -> String {
        // a last script marks the page with how many of its images decoded, for a reader (and
        // the headless-browser test) to check
        let check = "addEventListener('load',()=>{const i=[...document.images];\
document.body.dataset.imagesDecoded=i.filter(x=>x.complete&&x.naturalWidth>0).length+'/'+i.length;});";
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\
             <style>{STYLE}</style></head>\n<body>\n{}<script>{check}</script>\n</body></html>\n",
            escape(&self.title),
            self.body
        )
    }
}
