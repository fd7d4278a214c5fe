// The slice viewer of a verification grid: two dimensions on the axes, every other one fixed at
// the cell the reader picks. DATA (the GridSlices of src/report/slices.rs) is defined before this
// script runs; the viewer draws into the element with id "slices".
(function () {
  const root = document.getElementById("slices");
  const d = DATA, n = d.axes.length;
  const palette = ["#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#b07aa1", "#76b7b2", "#edc948", "#ff9da7",
                   "#9c755f", "#bab0ac"];
  const lo = Math.min(...d.values), hi = Math.max(...d.values);
  const colour = v => d.kind === "actions" ? palette[v % palette.length]
      : `hsl(${240 - 240 * (hi > lo ? (v - lo) / (hi - lo) : 0.5)},70%,55%)`;
  const axisX = select(0), axisY = select(Math.min(1, n - 1));
  const fixed = d.axes.map((a, k) => {
    const s = document.createElement("select");
    a.cells.forEach(([lo, hi], i) => {
      const o = document.createElement("option");
      o.value = i; o.textContent = lo === hi ? `${lo}` : `${lo.toPrecision(3)} … ${hi.toPrecision(3)}`;
      s.appendChild(o);
    });
    s.onchange = draw;
    return s;
  });
  const controls = document.createElement("div"), fixedBox = document.createElement("div");
  controls.append("x: ", axisX, " y: ", axisY);
  const canvas = document.createElement("canvas"), legend = document.createElement("div");
  root.append(controls, fixedBox, canvas, legend);
  const index = new Map(d.cells.map((c, i) => [c.join(","), i]));
  function select(initial) {
    const s = document.createElement("select");
    d.axes.forEach((a, k) => { const o = document.createElement("option"); o.value = k; o.textContent = a.name; s.appendChild(o); });
    s.value = initial; s.onchange = draw;
    return s;
  }
  function draw() {
    const x = +axisX.value, y = +axisY.value;
    fixedBox.replaceChildren();
    d.axes.forEach((a, k) => {
      if (k === x || k === y) return;
      const label = document.createElement("label");
      label.append(` ${a.name}: `, fixed[k]);
      fixedBox.append(label);
    });
    const nx = d.axes[x].cells.length, ny = d.axes[y].cells.length, size = Math.max(8, Math.floor(480 / Math.max(nx, ny)));
    canvas.width = nx * size; canvas.height = ny * size;
    const g = canvas.getContext("2d"), seen = new Map();
    for (let i = 0; i < nx; i++) for (let j = 0; j < ny; j++) {
      const cell = fixed.map(s => +s.value); cell[x] = i; cell[y] = j;
      const c = index.get(cell.join(","));
      g.fillStyle = c === undefined ? "#ffffff" : colour(d.values[c]);
      g.fillRect(i * size, (ny - 1 - j) * size, size - 1, size - 1);
      if (c !== undefined && d.kind === "actions") seen.set(d.labels[c], d.values[c]);
    }
    root.dataset.drawn = `${nx}x${ny}`;
    legend.replaceChildren();
    if (d.kind === "actions") {
      [...seen].sort((a, b) => a[1] - b[1]).forEach(([label, v]) => {
        const s = document.createElement("span");
        s.style.cssText = `background:${colour(v)};color:#fff;padding:0 .4em;margin-right:.4em`;
        s.textContent = label; legend.append(s);
      });
    } else {
      legend.textContent = `blue: ${lo.toPrecision(3)} … red: ${hi.toPrecision(3)} (midpoint of the first output's range)`;
    }
  }
  draw();
})();
