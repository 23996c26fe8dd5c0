"use strict";
// The report's 3D view: WebGL 2, no library. The mesh arrays come deflated in base64 from
// the page itself; nothing is fetched. The body's data attributes tell a test what happened.
(function () {
  const body = document.body;
  const errors = [];
  const fail = (what) => {
    errors.push(String(what));
    body.dataset.errors = String(errors.length);
    document.getElementById("status").textContent = "error: " + errors.join("; ");
  };
  window.addEventListener("error", (e) => fail(e.message));
  window.addEventListener("unhandledrejection", (e) => fail(e.reason));
  const consoleError = console.error.bind(console);
  console.error = (...args) => { fail(args.join(" ")); consoleError(...args); };

  const header = JSON.parse(document.getElementById("mesh-header").textContent);

  async function unpack() {
    const text = document.getElementById("mesh-data").textContent.trim();
    const raw = atob(text);
    const packed = new Uint8Array(raw.length);
    for (let i = 0; i < raw.length; i++) packed[i] = raw.charCodeAt(i);
    const stream = new Blob([packed]).stream().pipeThrough(new DecompressionStream("deflate"));
    const buffer = await new Response(stream).arrayBuffer();
    const kinds = { f32: Float32Array, u32: Uint32Array, u8: Uint8Array };
    const out = {};
    for (const [name, a] of Object.entries(header.arrays)) {
      out[name] = new kinds[a.type](buffer, a.offset, a.length);
    }
    return out;
  }

  // Colour maps: viridis by five stops; electrodes by the golden angle round the hue circle.
  const VIRIDIS = [[0.267, 0.005, 0.329], [0.231, 0.322, 0.545], [0.128, 0.567, 0.551], [0.369, 0.789, 0.383], [0.993, 0.906, 0.144]];
  function viridis(t) {
    t = Math.min(1, Math.max(0, t)) * (VIRIDIS.length - 1);
    const k = Math.min(VIRIDIS.length - 2, Math.floor(t)), f = t - k;
    return VIRIDIS[k].map((c, i) => c + f * (VIRIDIS[k + 1][i] - c));
  }
  const gradient = "linear-gradient(to right," + VIRIDIS.map((c) => "rgb(" + c.map((x) => Math.round(255 * x)).join(",") + ")").join(",") + ")";
  function hsl(h, s, l) {
    const a = s * Math.min(l, 1 - l);
    const f = (n) => { const k = (n + h / 30) % 12; return l - a * Math.max(-1, Math.min(k - 3, 9 - k, 1)); };
    return [f(0), f(8), f(4)];
  }
  const electrodeColour = (id) => hsl((id * 137.508) % 360, 0.75, 0.5);
  const SKIN = [0.86, 0.74, 0.64], UNMEASURED = [0.55, 0.55, 0.55];

  function compile(gl) {
    const vs = `#version 300 es
      in vec3 position; in vec3 normal; in vec3 colour;
      uniform mat4 view; uniform mat4 projection;
      out vec3 vNormal; out vec3 vColour; out vec3 vWorld;
      void main() { vWorld = position; vNormal = mat3(view) * normal; vColour = colour;
        gl_Position = projection * view * vec4(position, 1.0); }`;
    const fs = `#version 300 es
      precision highp float;
      in vec3 vNormal; in vec3 vColour; in vec3 vWorld;
      uniform vec4 plane; uniform bool clipping;
      out vec4 fragColour;
      void main() {
        if (clipping && dot(plane.xyz, vWorld) > plane.w) discard;
        float light = 0.35 + 0.65 * abs(normalize(vNormal).z);
        fragColour = vec4(vColour * light, 1.0); }`;
    const shader = (kind, src) => {
      const s = gl.createShader(kind);
      gl.shaderSource(s, src);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
      return s;
    };
    const p = gl.createProgram();
    gl.attachShader(p, shader(gl.VERTEX_SHADER, vs));
    gl.attachShader(p, shader(gl.FRAGMENT_SHADER, fs));
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
    return p;
  }

  // Triangles as flat-shaded, unindexed arrays: corners, face normals, colours.
  function triangles(nodes, corners, colourOf) {
    const n = corners.length / 3;
    const pos = new Float32Array(9 * n), nor = new Float32Array(9 * n), col = new Float32Array(9 * n);
    for (let t = 0; t < n; t++) {
      const a = 3 * corners[3 * t], b = 3 * corners[3 * t + 1], c = 3 * corners[3 * t + 2];
      const u = [nodes[b] - nodes[a], nodes[b + 1] - nodes[a + 1], nodes[b + 2] - nodes[a + 2]];
      const v = [nodes[c] - nodes[a], nodes[c + 1] - nodes[a + 1], nodes[c + 2] - nodes[a + 2]];
      const nx = u[1] * v[2] - u[2] * v[1], ny = u[2] * v[0] - u[0] * v[2], nz = u[0] * v[1] - u[1] * v[0];
      const len = Math.hypot(nx, ny, nz) || 1;
      for (let k = 0; k < 3; k++) {
        const i = 3 * corners[3 * t + k], o = 9 * t + 3 * k;
        pos[o] = nodes[i]; pos[o + 1] = nodes[i + 1]; pos[o + 2] = nodes[i + 2];
        nor[o] = nx / len; nor[o + 1] = ny / len; nor[o + 2] = nz / len;
        const cl = colourOf(t, corners[3 * t + k]);
        col[o] = cl[0]; col[o + 1] = cl[1]; col[o + 2] = cl[2];
      }
    }
    return { pos, nor, col, count: 3 * n };
  }

  function upload(gl, program, mesh) {
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    for (const [name, data] of [["position", mesh.pos], ["normal", mesh.nor], ["colour", mesh.col]]) {
      const at = gl.getAttribLocation(program, name);
      const buf = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, buf);
      gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
      gl.enableVertexAttribArray(at);
      gl.vertexAttribPointer(at, 3, gl.FLOAT, false, 0, 0);
    }
    gl.bindVertexArray(null);
    return { vao, count: mesh.count };
  }

  function multiply(a, b) {
    const o = new Float32Array(16);
    for (let i = 0; i < 4; i++) for (let j = 0; j < 4; j++) {
      let s = 0;
      for (let k = 0; k < 4; k++) s += a[k * 4 + j] * b[i * 4 + k];
      o[i * 4 + j] = s;
    }
    return o;
  }

  async function main() {
    const d = await unpack();
    const canvas = document.getElementById("gl");
    const gl = canvas.getContext("webgl2", { antialias: true, preserveDrawingBuffer: true });
    if (!gl) throw new Error("this browser gives no WebGL 2: the 3D view cannot be drawn (the tables below still hold every number)");
    const program = compile(gl);
    const nodes = d.nodes;
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < nodes.length; i += 3) for (let k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], nodes[i + k]); hi[k] = Math.max(hi[k], nodes[i + k]); }
    const centre = lo.map((x, k) => 0.5 * (x + hi[k]));
    const radius = 0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    // The deviation's colours run from 0 to the largest distance measured.
    const allowed = header.deviation ? header.deviation.allowed : 1;
    const largest = header.deviation ? Math.max(header.deviation.max, 1e-9) : 1;

    const colourSelect = document.getElementById("colour");
    let boundary = null;
    function makeBoundary() {
      const byDeviation = colourSelect.value === "deviation" && d.deviation;
      boundary = upload(gl, program, triangles(nodes, d.faces, (t, i) => {
        if (byDeviation) { const x = d.deviation[i]; return Number.isNaN(x) ? UNMEASURED : viridis(x / largest); }
        return d.tags[t] ? electrodeColour(d.tags[t]) : SKIN;
      }));
      const legend = document.getElementById("legend");
      legend.innerHTML = byDeviation
        ? `distance to the scan: 0 <span class="bar" style="background:${gradient}"></span> ${largest.toFixed(3)} mm (the largest; ${allowed.toFixed(3)} allowed); grey: not scanned (cap, filled hole)`
        : "";
    }
    makeBoundary();

    // The clip: every tet the plane crosses, drawn whole, coloured by its radius ratio.
    const clipBox = document.getElementById("clip"), axisSelect = document.getElementById("axis"), cut = document.getElementById("cut");
    let slice = null;
    function plane() {
      const k = { x: 0, y: 1, z: 2 }[axisSelect.value];
      const normal = [0, 0, 0];
      normal[k] = 1;
      return { k, normal, at: lo[k] + (hi[k] - lo[k]) * cut.value / 1000 };
    }
    function makeSlice() {
      if (!clipBox.checked) { slice = null; return; }
      const { k, at } = plane();
      const t = d.tets, picked = [], ratio = [];
      for (let e = 0; e < t.length / 4; e++) {
        let below = false, above = false;
        for (let c = 0; c < 4; c++) { const x = nodes[3 * t[4 * e + c] + k]; if (x <= at) below = true; else above = true; }
        if (below && above) {
          const [a, b, c, q] = [t[4 * e], t[4 * e + 1], t[4 * e + 2], t[4 * e + 3]];
          picked.push(a, b, c, a, b, q, a, c, q, b, c, q);
          ratio.push(d.radius_ratio[e] / 255, d.radius_ratio[e] / 255, d.radius_ratio[e] / 255, d.radius_ratio[e] / 255);
        }
      }
      // Radius ratios from 0.3 (and below) to 1 across the colour map.
      slice = upload(gl, program, triangles(nodes, picked, (f) => viridis((ratio[f] - 0.3) / 0.7)));
      body.dataset.tetsCut = String(picked.length / 12);
      const legend = document.getElementById("legend");
      legend.innerHTML = `tets cut: ${picked.length / 12}, radius ratio: 0.3 <span class="bar" style="background:${gradient}"></span> 1`;
    }

    // The camera: a rotation about the mesh's centre, a distance, a shift.
    let rot = [1, 0, 0, 0, 1, 0, 0, 0, 1], distance = 2.6 * radius, shift = [0, 0];
    function rotate(axis, angle) {
      const [x, y, z] = axis, c = Math.cos(angle), s = Math.sin(angle), t = 1 - c;
      const r = [t * x * x + c, t * x * y - s * z, t * x * z + s * y, t * x * y + s * z, t * y * y + c, t * y * z - s * x, t * x * z - s * y, t * y * z + s * x, t * z * z + c];
      const o = new Array(9);
      for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) o[3 * i + j] = r[3 * i] * rot[j] + r[3 * i + 1] * rot[3 + j] + r[3 * i + 2] * rot[6 + j];
      rot = o;
    }
    function matrices() {
      // view = translate(shift, -distance) · rot · translate(-centre), column-major.
      const v = new Float32Array(16);
      for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) v[j * 4 + i] = rot[3 * i + j];
      for (let i = 0; i < 3; i++) v[12 + i] = -(rot[3 * i] * centre[0] + rot[3 * i + 1] * centre[1] + rot[3 * i + 2] * centre[2]);
      v[12] += shift[0]; v[13] += shift[1]; v[14] -= distance; v[15] = 1;
      const f = 1 / Math.tan(Math.PI / 12), aspect = canvas.width / canvas.height;
      const near = Math.max(distance - 2 * radius, radius * 0.01), far = distance + 2 * radius;
      const p = new Float32Array(16);
      p[0] = f / aspect; p[5] = f; p[10] = (far + near) / (near - far); p[11] = -1; p[14] = 2 * far * near / (near - far);
      return { view: v, projection: p };
    }

    const labels = document.getElementById("labels"), showIds = document.getElementById("ids");
    const tagsOf = header.electrodes.map((e) => {
      const span = document.createElement("span");
      span.textContent = String(e.id);
      labels.appendChild(span);
      return { e, span };
    });

    function draw() {
      gl.viewport(0, 0, canvas.width, canvas.height);
      gl.clearColor(0.125, 0.141, 0.165, 1);
      gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
      gl.enable(gl.DEPTH_TEST);
      gl.useProgram(program);
      const { view, projection } = matrices();
      gl.uniformMatrix4fv(gl.getUniformLocation(program, "view"), false, view);
      gl.uniformMatrix4fv(gl.getUniformLocation(program, "projection"), false, projection);
      const p = plane();
      gl.uniform4f(gl.getUniformLocation(program, "plane"), p.normal[0], p.normal[1], p.normal[2], p.at);
      gl.uniform1i(gl.getUniformLocation(program, "clipping"), clipBox.checked ? 1 : 0);
      gl.bindVertexArray(boundary.vao);
      gl.drawArrays(gl.TRIANGLES, 0, boundary.count);
      if (slice) {
        gl.uniform1i(gl.getUniformLocation(program, "clipping"), 0);
        gl.bindVertexArray(slice.vao);
        gl.drawArrays(gl.TRIANGLES, 0, slice.count);
      }
      gl.bindVertexArray(null);
      // The labels of the electrodes facing the viewer (and not clipped away).
      const pv = multiply(projection, view);
      let shown = 0;
      for (const { e, span } of tagsOf) {
        const c = e.centre, nz = rot[6] * e.normal[0] + rot[7] * e.normal[1] + rot[8] * e.normal[2];
        const clipped = clipBox.checked && c[p.k] > p.at;
        const x = pv[0] * c[0] + pv[4] * c[1] + pv[8] * c[2] + pv[12], y = pv[1] * c[0] + pv[5] * c[1] + pv[9] * c[2] + pv[13];
        const w = pv[3] * c[0] + pv[7] * c[1] + pv[11] * c[2] + pv[15];
        const visible = showIds.checked && nz > 0.3 && !clipped && w > 0;
        span.style.display = visible ? "" : "none";
        if (visible) {
          shown++;
          span.style.left = ((x / w + 1) * 0.5 * canvas.clientWidth).toFixed(1) + "px";
          span.style.top = ((1 - y / w) * 0.5 * canvas.clientHeight).toFixed(1) + "px";
        }
      }
      return shown;
    }

    let dragging = null;
    canvas.addEventListener("mousedown", (e) => { dragging = { x: e.clientX, y: e.clientY, shift: e.shiftKey }; });
    window.addEventListener("mouseup", () => { dragging = null; });
    window.addEventListener("mousemove", (e) => {
      if (!dragging) return;
      const dx = e.clientX - dragging.x, dy = e.clientY - dragging.y;
      dragging.x = e.clientX; dragging.y = e.clientY;
      if (dragging.shift) { shift[0] += dx * distance / 800; shift[1] -= dy * distance / 800; }
      else { rotate([0, 1, 0], dx * 0.01); rotate([1, 0, 0], dy * 0.01); }
      requestAnimationFrame(draw);
    });
    canvas.addEventListener("wheel", (e) => { e.preventDefault(); distance *= Math.exp(e.deltaY * 0.001); requestAnimationFrame(draw); }, { passive: false });
    colourSelect.addEventListener("change", () => { makeBoundary(); if (clipBox.checked) makeSlice(); draw(); });
    for (const el of [clipBox, axisSelect, cut]) el.addEventListener("input", () => { makeSlice(); if (!clipBox.checked) makeBoundary(); draw(); });
    showIds.addEventListener("change", draw);

    // First view: looking down the mean electrode normal (the breast seen from the front).
    const mean = [0, 0, 0];
    for (const { e } of tagsOf) for (let k = 0; k < 3; k++) mean[k] += e.normal[k];
    const len = Math.hypot(...mean);
    if (len > 0) {
      const z = mean.map((x) => x / len), up = Math.abs(z[2]) < 0.9 ? [0, 0, 1] : [0, 1, 0];
      let x = [up[1] * z[2] - up[2] * z[1], up[2] * z[0] - up[0] * z[2], up[0] * z[1] - up[1] * z[0]];
      const lx = Math.hypot(...x);
      x = x.map((c) => c / lx);
      const y = [z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]];
      rot = [...x, ...y, ...z];
    }
    // A view asked for in the address: #colour=deviation&clip=z,0.5
    const asked = new URLSearchParams(location.hash.slice(1));
    if (asked.get("colour") && [...colourSelect.options].some((o) => o.value === asked.get("colour"))) { colourSelect.value = asked.get("colour"); makeBoundary(); }
    if (asked.get("clip")) {
      const [axis, share] = asked.get("clip").split(",");
      if (["x", "y", "z"].includes(axis)) axisSelect.value = axis;
      cut.value = String(Math.round(1000 * Math.min(1, Math.max(0, Number(share) || 0.5))));
      clipBox.checked = true;
      makeSlice();
    }
    const shown = draw();
    gl.finish();
    // The share of the view the mesh covers (pixels not of the background).
    const pixels = new Uint8Array(4 * canvas.width * canvas.height);
    gl.readPixels(0, 0, canvas.width, canvas.height, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
    let covered = 0;
    for (let i = 0; i < pixels.length; i += 4) if (Math.abs(pixels[i] - 32) + Math.abs(pixels[i + 1] - 36) + Math.abs(pixels[i + 2] - 42) > 12) covered++;
    body.dataset.covered = (covered / (canvas.width * canvas.height)).toFixed(3);
    const glError = gl.getError();
    if (glError !== gl.NO_ERROR) fail("WebGL error " + glError);
    document.getElementById("status").textContent = `${nodes.length / 3} nodes, ${d.faces.length / 3} boundary faces, ${d.tets.length / 4} tets`;
    body.dataset.electrodesDrawn = String(tagsOf.length);
    body.dataset.labelsShown = String(shown);
    body.dataset.renderMs = performance.now().toFixed(0);
    body.dataset.rendered = errors.length ? "0" : "1";
  }
  main().catch(fail);
})();
