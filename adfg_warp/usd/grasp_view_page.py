"""The viewer page of :mod:`adfg_warp.usd.grasp_view`: HTML, CSS and a small WebGL renderer, no external resources.

Placeholders: ``{{TITLE}}`` (escaped text), ``{{COUNT}}`` (grasp count), ``{{DATA}}`` (the JSON payload, with ``</``
escaped). Kept as a Python string so the page ships with the package without package-data entries.
"""

PAGE = r"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="adfg-grasp-count" content="{{COUNT}}">
<title>{{TITLE}}</title>
<style>
html, body { margin: 0; height: 100%; font: 13px system-ui, sans-serif; background: #f4f4f4; }
#wrap { display: flex; height: 100%; }
#view { flex: 1; min-width: 0; position: relative; }
#gl { width: 100%; height: 100%; display: block; background: #ffffff; cursor: grab; }
#side { width: 300px; overflow-y: auto; border-left: 1px solid #ccc; padding: 8px; box-sizing: border-box; }
#nav button { font-size: 14px; padding: 2px 10px; }
#info td { padding: 1px 6px; }
.item { padding: 3px 4px; border-bottom: 1px solid #e4e4e4; cursor: pointer; white-space: nowrap; }
.item:hover { background: #e8eefa; }
.item.cur { background: #cfdcf5; font-weight: 600; }
.ok { color: #1a7f37; } .bad { color: #b42318; } .na { color: #777; }
#legend { position: absolute; left: 8px; bottom: 8px; background: rgba(255,255,255,.8); padding: 4px 6px; }
#legend span { display: inline-block; width: 10px; height: 10px; margin: 0 3px 0 8px; }
</style>
</head>
<body data-grasp-count="{{COUNT}}">
<div id="wrap">
<div id="view"><canvas id="gl"></canvas>
<div id="legend"><span style="background:#bfbfbf"></span>other<span style="background:#598cd9"></span>grasp part
<span style="background:#f25933"></span>functional part<span style="background:#edc799"></span>hand
 &nbsp;(drag: orbit, wheel: zoom, arrow keys: next/previous)</div></div>
<div id="side">
<div id="nav"><button id="prev">&#9664;</button> <b id="pos"></b> <button id="next">&#9654;</button></div>
<table id="info"></table>
<div id="list"></div>
</div>
</div>
<script id="data" type="application/json">{{DATA}}</script>
<script>
"use strict";
const D = JSON.parse(document.getElementById("data").textContent);
const canvas = document.getElementById("gl");
const gl = canvas.getContext("webgl", {antialias: true, preserveDrawingBuffer: true});
const VS = "attribute vec3 p; attribute vec3 n; attribute vec4 c; uniform mat4 mvp; varying vec3 vn; varying vec4 vc;" +
  "void main() { gl_Position = mvp * vec4(p, 1.0); vn = n; vc = c; }";
const FS = "precision mediump float; varying vec3 vn; varying vec4 vc; uniform vec3 light;" +
  "void main() { float d = abs(dot(normalize(vn), light)); gl_FragColor = vec4(vc.rgb * (0.35 + 0.65 * d), vc.a); }";
function shader(type, src) {
  const s = gl.createShader(type); gl.shaderSource(s, src); gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
  return s;
}
const prog = gl.createProgram();
gl.attachShader(prog, shader(gl.VERTEX_SHADER, VS)); gl.attachShader(prog, shader(gl.FRAGMENT_SHADER, FS));
gl.linkProgram(prog); gl.useProgram(prog);
const loc = {p: gl.getAttribLocation(prog, "p"), n: gl.getAttribLocation(prog, "n"), c: gl.getAttribLocation(prog, "c"),
  mvp: gl.getUniformLocation(prog, "mvp"), light: gl.getUniformLocation(prog, "light")};

function mesh(pos, nrm, col) {  // non-indexed triangles: Float32Arrays of 3, 3 and 4 floats per vertex
  const make = (a) => { const b = gl.createBuffer(); gl.bindBuffer(gl.ARRAY_BUFFER, b);
    gl.bufferData(gl.ARRAY_BUFFER, a, gl.STATIC_DRAW); return b; };
  return {p: make(pos), n: make(nrm), c: make(col), count: pos.length / 3, pos: pos};
}
function drop(m) { if (m) { gl.deleteBuffer(m.p); gl.deleteBuffer(m.n); gl.deleteBuffer(m.c); } }
function draw(m) {
  for (const [k, size] of [["p", 3], ["n", 3], ["c", 4]]) {
    gl.bindBuffer(gl.ARRAY_BUFFER, m[k]); gl.enableVertexAttribArray(loc[k]);
    gl.vertexAttribPointer(loc[k], size, gl.FLOAT, false, 0, 0);
  }
  gl.drawArrays(gl.TRIANGLES, 0, m.count);
}

function objectMesh(o, s) {  // flat-shaded, one colour per face, scaled by the grasp's scale factor
  const v = o.vertices, f = o.faces, nf = f.length / 3;
  const pos = new Float32Array(nf * 9), nrm = new Float32Array(nf * 9), col = new Float32Array(nf * 12);
  for (let t = 0; t < nf; t++) {
    const a = f[3 * t] * 3, b = f[3 * t + 1] * 3, c = f[3 * t + 2] * 3;
    const e1 = [v[b] - v[a], v[b + 1] - v[a + 1], v[b + 2] - v[a + 2]];
    const e2 = [v[c] - v[a], v[c + 1] - v[a + 1], v[c + 2] - v[a + 2]];
    const nx = e1[1] * e2[2] - e1[2] * e2[1], ny = e1[2] * e2[0] - e1[0] * e2[2], nz = e1[0] * e2[1] - e1[1] * e2[0];
    const len = Math.hypot(nx, ny, nz) || 1;
    [a, b, c].forEach((idx, k) => {
      for (let j = 0; j < 3; j++) pos[9 * t + 3 * k + j] = v[idx + j] * s;
      nrm[9 * t + 3 * k] = nx / len; nrm[9 * t + 3 * k + 1] = ny / len; nrm[9 * t + 3 * k + 2] = nz / len;
      for (let j = 0; j < 3; j++) col[12 * t + 4 * k + j] = o.colours[3 * t + j];
      col[12 * t + 4 * k + 3] = 1.0;
    });
  }
  return mesh(pos, nrm, col);
}

function rotate(q, x, y, z) {  // quaternion (x, y, z, w) applied to a vector: v + 2w(u x v) + 2u x (u x v)
  const tx = 2 * (q[1] * z - q[2] * y), ty = 2 * (q[2] * x - q[0] * z), tz = 2 * (q[0] * y - q[1] * x);
  return [x + q[3] * tx + q[1] * tz - q[2] * ty, y + q[3] * ty + q[2] * tx - q[0] * tz,
          z + q[3] * tz + q[0] * ty - q[1] * tx];
}
function handMesh(g) {  // the primitives' triangles, each moved by its link's FK pose
  const H = D.hand_mesh, nv = H.pos.length / 3;
  const pos = new Float32Array(nv * 3), nrm = new Float32Array(nv * 3), col = new Float32Array(nv * 4);
  for (let i = 0; i < nv; i++) {
    const l = H.link[Math.floor(i / 3)], q = g.link_quat.slice(4 * l, 4 * l + 4);
    const p = rotate(q, H.pos[3 * i], H.pos[3 * i + 1], H.pos[3 * i + 2]);
    const n = rotate(q, H.nrm[3 * i], H.nrm[3 * i + 1], H.nrm[3 * i + 2]);
    for (let j = 0; j < 3; j++) { pos[3 * i + j] = p[j] + g.link_pos[3 * l + j]; nrm[3 * i + j] = n[j]; }
    for (let j = 0; j < 4; j++) col[4 * i + j] = H.colour[j];
  }
  return mesh(pos, nrm, col);
}

function mul(a, b) {  // 4x4 column-major
  const o = new Float32Array(16);
  for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) {
    let s = 0; for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k]; o[c * 4 + r] = s;
  }
  return o;
}
function perspective(fovy, aspect, near, far) {
  const f = 1 / Math.tan(fovy / 2), o = new Float32Array(16);
  o[0] = f / aspect; o[5] = f; o[10] = (far + near) / (near - far); o[11] = -1; o[14] = 2 * far * near / (near - far);
  return o;
}
function lookAt(eye, at, up) {
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; };
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const z = norm(sub(eye, at)), x = norm(cross(up, z)), y = cross(z, x);
  return new Float32Array([x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0,
                           -dot(x, eye), -dot(y, eye), -dot(z, eye), 1]);
}

const view = {yaw: -0.9, pitch: 0.45, zoom: 1.0, centre: [0, 0, 0], radius: 0.2};
let current = 0, objMesh = null, hMesh = null;
function frame() {
  const w = canvas.clientWidth, h = canvas.clientHeight, dpr = window.devicePixelRatio || 1;
  if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
    canvas.width = Math.round(w * dpr); canvas.height = Math.round(h * dpr);
  }
  gl.viewport(0, 0, canvas.width, canvas.height);
  gl.clearColor(1, 1, 1, 1); gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
  const fov = 0.7, dist = view.radius / Math.sin(fov / 2) * view.zoom;
  const cp = Math.cos(view.pitch);
  const dir = [cp * Math.cos(view.yaw), cp * Math.sin(view.yaw), Math.sin(view.pitch)];
  const eye = dir.map((d, i) => view.centre[i] + dist * d);
  const mvp = mul(perspective(fov, canvas.width / Math.max(canvas.height, 1), dist / 100, dist * 10),
                  lookAt(eye, view.centre, [0, 0, 1]));
  gl.uniformMatrix4fv(loc.mvp, false, mvp); gl.uniform3fv(loc.light, dir);
  gl.enable(gl.DEPTH_TEST); gl.disable(gl.CULL_FACE);
  gl.disable(gl.BLEND); gl.depthMask(true); draw(objMesh);
  gl.enable(gl.BLEND); gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA); gl.depthMask(false); draw(hMesh);
  gl.depthMask(true);
}

const mm = (x) => x === null ? "-" : (x * 1000).toFixed(1) + " mm";
function verdict(g) {
  if (!g.validated) return ["not validated", "na"];
  return g.success ? [g.func_success ? "held, functional press" : "held", "ok"] : ["dropped", "bad"];
}
function describe(g) {
  return `row ${g.row}, ${D.objects[g.object].name}, scale ${g.scale.toFixed(3)}, ` +
    `${g.accepted ? "accepted" : "rejected"}, ${verdict(g)[0]}; ` +
    Object.entries(g.metrics).map(([k, v]) => `${k} ${mm(v)}`).join(", ");
}
function show(k) {
  current = (k + D.grasps.length) % D.grasps.length;
  const g = D.grasps[current];
  drop(objMesh); drop(hMesh);
  objMesh = objectMesh(D.objects[g.object], g.scale); hMesh = handMesh(g);
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (const m of [objMesh, hMesh]) for (let i = 0; i < m.pos.length; i++) {
    lo[i % 3] = Math.min(lo[i % 3], m.pos[i]); hi[i % 3] = Math.max(hi[i % 3], m.pos[i]);
  }
  view.centre = lo.map((l, i) => (l + hi[i]) / 2);
  view.radius = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) * 0.6;
  document.getElementById("pos").textContent = `grasp ${current + 1} / ${D.grasps.length}`;
  const [text, cls] = verdict(g);
  document.getElementById("info").innerHTML =
    `<tr><td>row</td><td>${g.row}</td></tr><tr><td>object</td><td>${D.objects[g.object].name}</td></tr>` +
    `<tr><td>scale</td><td>${g.scale.toFixed(3)}</td></tr>` +
    `<tr><td>filters</td><td>${g.accepted ? "accepted" : "rejected"}</td></tr>` +
    `<tr><td>six-axis</td><td class="${cls}">${text}</td></tr>` +
    Object.entries(g.metrics).map(([k, v]) => `<tr><td>${k}</td><td>${mm(v)}</td></tr>`).join("");
  document.querySelectorAll(".item").forEach((el, i) => el.classList.toggle("cur", i === current));
  frame();
}

const list = document.getElementById("list");
D.grasps.forEach((g, i) => {
  const el = document.createElement("div");
  const [text, cls] = verdict(g);
  el.className = "item"; el.title = describe(g);
  el.innerHTML = `#${g.row} ${D.objects[g.object].name} <span class="${cls}">${text}</span><br>` +
    `d_g ${mm(g.metrics.d_g)} d_f ${mm(g.metrics.d_f)}`;
  el.onclick = () => show(i);
  list.appendChild(el);
});
document.getElementById("prev").onclick = () => show(current - 1);
document.getElementById("next").onclick = () => show(current + 1);
document.addEventListener("keydown", (e) => {
  if (e.key === "ArrowRight") show(current + 1); else if (e.key === "ArrowLeft") show(current - 1);
});
let drag = null;
canvas.addEventListener("mousedown", (e) => { drag = [e.clientX, e.clientY]; });
window.addEventListener("mouseup", () => { drag = null; });
window.addEventListener("mousemove", (e) => {
  if (!drag) return;
  view.yaw -= (e.clientX - drag[0]) * 0.01;
  view.pitch = Math.max(-1.5, Math.min(1.5, view.pitch + (e.clientY - drag[1]) * 0.01));
  drag = [e.clientX, e.clientY]; frame();
});
canvas.addEventListener("wheel", (e) => { e.preventDefault(); view.zoom *= Math.exp(e.deltaY * 0.001); frame(); },
                        {passive: false});
window.addEventListener("resize", frame);
show(0);
document.body.setAttribute("data-rendered", "1");
</script>
</body>
</html>
"""
