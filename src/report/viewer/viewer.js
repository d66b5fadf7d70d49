// flexmb viewer: draws a run's frames (or a scene's modes) from the page's
// data (src/report/viewer/mod.rs writes it; geometry.rs says how points
// are encoded) and plots the sensor histories with uPlot.
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("data").textContent);
  const G = D.geometry;
  const RUN = D.kind === "run";
  const decode = (v) => v.v.map((x) => x * v.q);

  // ------------------------------------------------------------ state
  const q = new Float64Array(D.n_q); // the drawn coordinates (m, slopes, rad)
  const frameTimes = RUN ? decode(D.frames.t) : null;
  const PHASES = 120; // slider positions per period of a mode
  const steps = RUN ? frameTimes.length : PHASES;
  const endTime = RUN ? frameTimes[steps - 1] : 1;
  const shapes = RUN ? null : D.modes.map((m) => decode(m.shape));
  const S = {
    index: 0, // frame (run) or phase step (modes)
    time: 0, // simulated time (run, s) or phase (modes, 0..1)
    mode: 0,
    mag: RUN ? D.deformation.magnification : D.amplitude,
    playing: false,
    speed: 1,
    names: true,
  };
  // What the last draw placed: every beam's nodes (m).
  let drawn = { beams: [] };

  // Fills q with the state of step `index` at magnification `mag`.
  function fillRun(index, mag) {
    const F = D.frames.data[index];
    const pq = D.quanta.position, aq = D.quanta.angle, dq = D.quanta.deformation;
    let s = 0;
    for (const b of G.beams) {
      const cx = F[s] * pq, cy = F[s + 1] * pq, th = F[s + 2] * aq;
      s += 3;
      const c = Math.cos(th), sn = Math.sin(th);
      const ux = c * b.direction[0] - sn * b.direction[1];
      const uy = sn * b.direction[0] + c * b.direction[1];
      const l = b.element_length, n = b.elements;
      for (let i = 0; i <= n; i++) {
        const arc = i * l - 0.5 * n * l; // from the reference centroid
        const o = b.offset + 4 * i;
        q[o] = cx + arc * ux + mag * F[s] * dq;
        q[o + 1] = cy + arc * uy + mag * F[s + 1] * dq;
        q[o + 2] = ux + (mag * F[s + 2] * dq) / l;
        q[o + 3] = uy + (mag * F[s + 3] * dq) / l;
        s += 4;
      }
    }
    for (const r of G.rigids) {
      q[r.offset] = F[s] * pq;
      q[r.offset + 1] = F[s + 1] * pq;
      q[r.offset + 2] = F[s + 2] * aq;
      s += 3;
    }
    for (const m of G.masses) {
      q[m.offset] = F[s] * pq;
      q[m.offset + 1] = F[s + 1] * pq;
      s += 2;
    }
  }

  // Fills q with q0 + a sin(2 pi phase) phi of mode `mode`.
  function fillMode(phase, mode, amplitude) {
    const f = amplitude * Math.sin(2 * Math.PI * phase), phi = shapes[mode];
    for (let i = 0; i < q.length; i++) q[i] = D.q0[i] + f * phi[i];
  }

  function fill(index) {
    if (RUN) fillRun(index, S.mag);
    else fillMode(index / PHASES, S.mode, S.mag);
  }

  // A point of the geometry at q (see geometry.rs).
  function at(P) {
    if ("g" in P) return P.g;
    if ("n" in P) return [q[P.n], q[P.n + 1]];
    if ("r" in P) {
      const th = q[P.r + 2], c = Math.cos(th), s = Math.sin(th);
      return [q[P.r] + c * P.l[0] - s * P.l[1], q[P.r + 1] + s * P.l[0] + c * P.l[1]];
    }
    if ("a" in P) {
      const th = q[P.a], c = Math.cos(th), s = Math.sin(th);
      return [c * P.l[0] - s * P.l[1], s * P.l[0] + c * P.l[1]];
    }
    const p = [0, 0];
    for (let k = 0; k < 4; k++) {
      p[0] += P.w[k] * q[P.b + 2 * k];
      p[1] += P.w[k] * q[P.b + 2 * k + 1];
    }
    return p;
  }

  // The beam's curve: `per` points per element through the cubic Hermite
  // shape functions of its nodes' positions and slopes; `nodes` gets the
  // points placed at the nodes (xi = 0 of each element, xi = 1 of the last).
  function beamCurve(b, per, nodes) {
    const pts = [], l = b.element_length;
    for (let e = 0; e < b.elements; e++) {
      const o = b.offset + 4 * e;
      const last = e === b.elements - 1;
      for (let j = 0; j <= (last ? per : per - 1); j++) {
        const x = j / per, x2 = x * x, x3 = x2 * x;
        const s1 = 1 - 3 * x2 + 2 * x3, s2 = l * (x - 2 * x2 + x3);
        const s3 = 3 * x2 - 2 * x3, s4 = l * (x3 - x2);
        const p = [
          s1 * q[o] + s2 * q[o + 2] + s3 * q[o + 4] + s4 * q[o + 6],
          s1 * q[o + 1] + s2 * q[o + 3] + s3 * q[o + 5] + s4 * q[o + 7],
        ];
        if (nodes && j === 0) nodes.push(p);
        if (nodes && j === per) nodes.push(p);
        pts.push(p);
      }
    }
    return pts;
  }

  function shapeRadius(shape) {
    if (!shape) return 0;
    if ("ball" in shape) return shape.ball;
    if ("cuboid" in shape) return Math.hypot(shape.cuboid[0], shape.cuboid[1]);
    if ("capsule" in shape) return shape.capsule.half_height + shape.capsule.radius;
    return Math.max(...shape.convex.map((v) => Math.hypot(v[0], v[1])));
  }

  // ------------------------------------------------------------ view
  const canvas = document.getElementById("view");
  const ctx = canvas.getContext("2d");
  const V = { cx: 0, cy: 0, scale: 1, w: 1, h: 1, rails: [] };
  const MARGIN = 40; // px round the motion, for the markers and names

  // Equal axes fitted to every state at the current magnification, and
  // each prismatic guide's extent along its axis.
  function fitView() {
    const lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
    const add = (p, r) => {
      for (let c = 0; c < 2; c++) {
        lo[c] = Math.min(lo[c], p[c] - (r || 0));
        hi[c] = Math.max(hi[c], p[c] + (r || 0));
      }
    };
    const prismatic = G.joints.filter((j) => j.type === "prismatic");
    const rails = prismatic.map(() => [Infinity, -Infinity]);
    for (let k = 0; k < steps; k++) {
      fill(k);
      G.beams.forEach((b) => beamCurve(b, 4, null).forEach((p) => add(p)));
      G.rigids.forEach((r) => add([q[r.offset], q[r.offset + 1]], shapeRadius(r.shape)));
      G.masses.forEach((m) => add([q[m.offset], q[m.offset + 1]]));
      G.joints.forEach((j) => j.points.forEach((p) => add(at(p))));
      G.springs.forEach((s) => { add(at(s.a)); add(at(s.b)); });
      prismatic.forEach((j, i) => {
        const a = at(j.axis), p = at(j.points[0]), o = at(j.points[j.points.length - 1]);
        const s = (p[0] - o[0]) * a[0] + (p[1] - o[1]) * a[1];
        rails[i][0] = Math.min(rails[i][0], s);
        rails[i][1] = Math.max(rails[i][1], s);
      });
    }
    G.ground.forEach((g) => add(g));
    let span = Math.max(hi[0] - lo[0], hi[1] - lo[1], 1e-9 * D.view, 1e-300);
    V.rails = rails.map((r) => [r[0] - 0.05 * span, r[1] + 0.05 * span]);
    // The guides' ends, where the guide is fixed (along a ground axis).
    prismatic.forEach((j, i) => {
      if (!("g" in j.axis)) return;
      const a = j.axis.g, o = at(j.points[j.points.length - 1]);
      V.rails[i].forEach((s) => add([o[0] + s * a[0], o[1] + s * a[1]]));
    });
    span = Math.max(hi[0] - lo[0], hi[1] - lo[1], span);
    if (span < 1e-6 * D.view) {
      // No extent and no motion (a point mass at rest): the page's view
      // size around it, not a zoom onto round-off.
      for (let c = 0; c < 2; c++) {
        const mid = 0.5 * (lo[c] + hi[c]);
        lo[c] = mid - 0.5 * D.view;
        hi[c] = mid + 0.5 * D.view;
      }
      span = D.view;
    }
    const dpr = window.devicePixelRatio || 1;
    V.w = canvas.clientWidth;
    V.h = canvas.clientHeight;
    canvas.width = Math.round(V.w * dpr);
    canvas.height = Math.round(V.h * dpr);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    V.cx = 0.5 * (lo[0] + hi[0]);
    V.cy = 0.5 * (lo[1] + hi[1]);
    const sx = (V.w - 2 * MARGIN) / Math.max(hi[0] - lo[0], 1e-12 * span);
    const sy = (V.h - 2 * MARGIN) / Math.max(hi[1] - lo[1], 1e-12 * span);
    V.scale = Math.max(Math.min(sx, sy), 1e-300);
  }

  const X = (p) => 0.5 * V.w + (p[0] - V.cx) * V.scale;
  const Y = (p) => 0.5 * V.h - (p[1] - V.cy) * V.scale;

  // ------------------------------------------------------------ drawing
  const INK = "#222", BEAM = "#1f5fbf", RIGID = "#b86a00", RIGID_FILL = "rgba(244, 180, 90, 0.45)";
  const SPRING = "#2a8a3a", DRIVER = "#c62828", GROUND = "#777";

  function polyline(pts) {
    ctx.beginPath();
    pts.forEach((p, i) => (i ? ctx.lineTo(X(p), Y(p)) : ctx.moveTo(X(p), Y(p))));
  }

  function groundMarker(g) {
    const x = X(g), y = Y(g);
    ctx.strokeStyle = GROUND;
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.moveTo(x, y);
    ctx.lineTo(x - 8, y + 11);
    ctx.lineTo(x + 8, y + 11);
    ctx.closePath();
    ctx.moveTo(x - 13, y + 11);
    ctx.lineTo(x + 13, y + 11);
    for (let k = -12; k <= 10; k += 5) {
      ctx.moveTo(x + k, y + 17);
      ctx.lineTo(x + k + 5, y + 11);
    }
    ctx.stroke();
  }

  function rail(j, extent) {
    const a = at(j.axis), o = at(j.points[j.points.length - 1]);
    const p0 = [o[0] + extent[0] * a[0], o[1] + extent[0] * a[1]];
    const p1 = [o[0] + extent[1] * a[0], o[1] + extent[1] * a[1]];
    const nx = -a[1] * 5, ny = -a[0] * 5; // 5 px either side, y down
    ctx.strokeStyle = GROUND;
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (const s of [-1, 1]) {
      ctx.moveTo(X(p0) + s * nx, Y(p0) + s * ny);
      ctx.lineTo(X(p1) + s * nx, Y(p1) + s * ny);
    }
    ctx.stroke();
  }

  function spring(a, b) {
    const x0 = X(a), y0 = Y(a), x1 = X(b), y1 = Y(b);
    const len = Math.hypot(x1 - x0, y1 - y0);
    ctx.strokeStyle = SPRING;
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.moveTo(x0, y0);
    if (len > 24) {
      const ux = (x1 - x0) / len, uy = (y1 - y0) / len, coils = 10, lead = 0.15 * len;
      ctx.lineTo(x0 + lead * ux, y0 + lead * uy);
      for (let k = 1; k < 2 * coils; k++) {
        const s = lead + ((len - 2 * lead) * k) / (2 * coils), side = k % 2 ? 6 : -6;
        ctx.lineTo(x0 + s * ux - side * uy, y0 + s * uy + side * ux);
      }
      ctx.lineTo(x1 - lead * ux, y1 - lead * uy);
    }
    ctx.lineTo(x1, y1);
    ctx.stroke();
  }

  function coil(p) {
    const x = X(p), y = Y(p);
    ctx.strokeStyle = SPRING;
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    for (let k = 0; k <= 60; k++) {
      const a = (k / 60) * 5 * Math.PI, r = 3 + (k / 60) * 9;
      const px = x + r * Math.cos(a), py = y - r * Math.sin(a);
      k ? ctx.lineTo(px, py) : ctx.moveTo(px, py);
    }
    ctx.stroke();
  }

  function rigidBody(r) {
    const o = r.offset, c = [q[o], q[o + 1]], th = q[o + 2];
    const world = (l) => [c[0] + Math.cos(th) * l[0] - Math.sin(th) * l[1], c[1] + Math.sin(th) * l[0] + Math.cos(th) * l[1]];
    const shape = r.shape;
    ctx.fillStyle = RIGID_FILL;
    ctx.strokeStyle = RIGID;
    ctx.lineWidth = 1.5;
    if (!shape) {
      ctx.lineWidth = 6;
      ctx.lineCap = "round";
      for (const s of r.spokes) {
        polyline([c, world(s)]);
        ctx.stroke();
      }
      ctx.lineCap = "butt";
      // The centre-of-mass symbol: a ring with two quarters filled.
      const x = X(c), y = Y(c);
      ctx.lineWidth = 1.5;
      ctx.fillStyle = "#fff";
      ctx.beginPath();
      ctx.arc(x, y, 6, 0, 2 * Math.PI);
      ctx.fill();
      ctx.fillStyle = INK;
      for (const a0 of [0, Math.PI]) {
        ctx.beginPath();
        ctx.moveTo(x, y);
        ctx.arc(x, y, 6, a0 - th, a0 - th + Math.PI / 2);
        ctx.closePath();
        ctx.fill();
      }
      ctx.strokeStyle = INK;
      ctx.beginPath();
      ctx.arc(x, y, 6, 0, 2 * Math.PI);
      ctx.stroke();
      return;
    }
    ctx.beginPath();
    if ("ball" in shape) {
      ctx.arc(X(c), Y(c), shape.ball * V.scale, 0, 2 * Math.PI);
    } else if ("capsule" in shape) {
      const { half_height: h, radius: rad } = shape.capsule, n = 24, pts = [];
      for (let k = 0; k <= n; k++) {
        const a = (Math.PI * k) / n;
        pts.push(world([rad * Math.cos(a), h + rad * Math.sin(a)]));
      }
      for (let k = 0; k <= n; k++) {
        const a = Math.PI + (Math.PI * k) / n;
        pts.push(world([rad * Math.cos(a), -h + rad * Math.sin(a)]));
      }
      pts.forEach((p, i) => (i ? ctx.lineTo(X(p), Y(p)) : ctx.moveTo(X(p), Y(p))));
      ctx.closePath();
    } else {
      const [a, b] = shape.cuboid || [0, 0];
      const corners = "cuboid" in shape ? [[-a, -b], [a, -b], [a, b], [-a, b]] : shape.convex;
      corners.map(world).forEach((p, i) => (i ? ctx.lineTo(X(p), Y(p)) : ctx.moveTo(X(p), Y(p))));
      ctx.closePath();
    }
    ctx.fill();
    ctx.stroke();
    // Its orientation: the local x axis from the centre.
    const reach = "ball" in shape ? shape.ball : 0.5 * shapeRadius(shape);
    polyline([c, world([reach, 0])]);
    ctx.stroke();
  }

  function jointMarker(j) {
    const p = at(j.points[0]), x = X(p), y = Y(p);
    ctx.lineWidth = 1.5;
    ctx.strokeStyle = INK;
    if (j.type === "revolute") {
      ctx.fillStyle = "#fff";
      ctx.beginPath();
      ctx.arc(x, y, 4.5, 0, 2 * Math.PI);
      ctx.fill();
      ctx.stroke();
    } else if (j.type === "weld" || j.type === "clamp") {
      ctx.fillStyle = INK;
      ctx.fillRect(x - 4.5, y - 4.5, 9, 9);
    } else if (j.type === "prismatic") {
      const a = at(j.axis), ang = -Math.atan2(a[1], a[0]);
      ctx.save();
      ctx.translate(x, y);
      ctx.rotate(ang);
      ctx.fillStyle = "#fff";
      ctx.fillRect(-8, -5, 16, 10);
      ctx.strokeRect(-8, -5, 16, 10);
      ctx.restore();
    } else if (j.type === "driver") {
      ctx.strokeStyle = DRIVER;
      ctx.fillStyle = DRIVER;
      ctx.beginPath();
      if (j.coordinate === "angle") {
        ctx.arc(x, y, 13, -0.25 * Math.PI, 1.25 * Math.PI, true);
        ctx.stroke();
        const a = 1.25 * Math.PI, hx = x + 13 * Math.cos(a), hy = y + 13 * Math.sin(a);
        ctx.beginPath();
        ctx.moveTo(hx - 5, hy - 1);
        ctx.lineTo(hx + 3, hy - 3);
        ctx.lineTo(hx, hy + 5);
        ctx.fill();
      } else {
        const [dx, dy] = j.coordinate === "x" ? [1, 0] : [0, -1];
        ctx.moveTo(x - 14 * dx, y - 14 * dy);
        ctx.lineTo(x + 14 * dx, y + 14 * dy);
        ctx.stroke();
      }
    }
  }

  function label(text, p, dx, dy) {
    ctx.fillStyle = "#444";
    ctx.font = "12px system-ui, sans-serif";
    ctx.fillText(text, X(p) + dx, Y(p) + dy);
  }

  function draw() {
    fill(S.index);
    ctx.clearRect(0, 0, V.w, V.h);
    const prismatic = G.joints.filter((j) => j.type === "prismatic");
    prismatic.forEach((j, i) => rail(j, V.rails[i]));
    G.ground.forEach(groundMarker);
    G.springs.forEach((s) => spring(at(s.a), at(s.b)));
    G.rigids.forEach(rigidBody);
    drawn = { beams: [] };
    G.beams.forEach((b, i) => {
      const nodes = [];
      const pts = beamCurve(b, D.curve_points[i], nodes);
      drawn.beams.push({ name: b.name, nodes: nodes });
      ctx.strokeStyle = BEAM;
      ctx.lineWidth = 3;
      ctx.lineJoin = "round";
      polyline(pts);
      ctx.stroke();
      ctx.fillStyle = BEAM;
      nodes.forEach((p) => ctx.fillRect(X(p) - 1.5, Y(p) - 1.5, 3, 3));
    });
    G.masses.forEach((m) => {
      const p = [q[m.offset], q[m.offset + 1]];
      ctx.fillStyle = INK;
      ctx.beginPath();
      ctx.arc(X(p), Y(p), 6, 0, 2 * Math.PI);
      ctx.fill();
    });
    G.rotational.forEach((r) => coil(at(r.at)));
    G.joints.forEach(jointMarker);
    if (S.names) {
      G.beams.forEach((b, i) => {
        const n = drawn.beams[i].nodes;
        label(b.name, n[Math.floor(n.length / 2)], 6, -8);
      });
      G.rigids.forEach((r) => label(r.name, [q[r.offset], q[r.offset + 1]], 9, 16));
      G.masses.forEach((m) => label(m.name, [q[m.offset], q[m.offset + 1]], 9, -9));
    }
    scaleBar();
    updateClock();
  }

  // A bar of a round length in the lower left corner.
  function scaleBar() {
    const target = 120 / V.scale, decade = Math.pow(10, Math.floor(Math.log10(target)));
    const len = [5, 2, 1].map((k) => k * decade).find((x) => x <= target) || decade;
    const px = len * V.scale, x = 12, y = V.h - 12;
    ctx.strokeStyle = INK;
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.moveTo(x, y - 4);
    ctx.lineTo(x, y);
    ctx.lineTo(x + px, y);
    ctx.lineTo(x + px, y - 4);
    ctx.stroke();
    ctx.fillStyle = INK;
    ctx.font = "12px system-ui, sans-serif";
    ctx.fillText(format(len) + " m", x + 4, y - 6);
  }

  // ------------------------------------------------------------ controls
  const $ = (id) => document.getElementById(id);
  const format = (x) => (x === 0 ? "0" : Math.abs(x) >= 1e-3 && Math.abs(x) < 1e4 ? String(+x.toPrecision(4)) : x.toExponential(3));

  function updateClock() {
    if (RUN) {
      $("clock").textContent = "t = " + S.time.toFixed(4) + " s of " + format(endTime) + " s (frame " + (S.index + 1) + " of " + steps + ")";
    } else {
      const m = D.modes[S.mode], f = Math.abs(m.frequency_hz);
      const when = f > 0 ? ", t = " + format(S.time / f) + " s of the period " + format(1 / f) + " s" : "";
      $("clock").textContent = "ωt = " + Math.round(360 * S.time) + "°" + when;
    }
    $("time").value = S.index;
    const t = RUN ? S.time : null;
    charts.forEach((c) => {
      const x = c.u.valToPos(t, "x");
      c.line.style.left = (isFinite(x) ? x : -10) + "px";
    });
  }

  // The frame nearest time t (s).
  function nearestFrame(t) {
    let a = 0, b = steps - 1;
    while (b - a > 1) {
      const m = (a + b) >> 1;
      if (frameTimes[m] <= t) a = m;
      else b = m;
    }
    return Math.abs(frameTimes[b] - t) < Math.abs(t - frameTimes[a]) ? b : a;
  }

  function seek(index) {
    S.index = Math.max(0, Math.min(steps - 1, index));
    S.time = RUN ? frameTimes[S.index] : S.index / PHASES;
    draw();
  }

  function seekTime(t) {
    if (RUN) seek(nearestFrame(t));
    else seek(Math.round(t * PHASES) % PHASES);
  }

  function setMagnification(m) {
    S.mag = m;
    $("mag").value = +m.toPrecision(6);
    fitView();
    draw();
  }

  let last = null;
  function tick(ts) {
    if (!S.playing) return;
    if (last !== null) {
      const dt = Math.min(0.1, (ts - last) / 1000);
      if (RUN) {
        S.time += dt * S.speed;
        if (S.time > endTime) S.time = 0;
        S.index = nearestFrame(S.time);
      } else {
        S.time = (S.time + (dt * S.speed) / 2) % 1;
        S.index = Math.round(S.time * PHASES) % PHASES;
      }
      draw();
    }
    last = ts;
    requestAnimationFrame(tick);
  }

  function play(on) {
    S.playing = on;
    $("play").textContent = on ? "Pause" : "Play";
    last = null;
    if (on) requestAnimationFrame(tick);
  }

  function speeds() {
    const list = [];
    for (let e = -5; e <= 1; e++) for (const k of [1, 2, 5]) list.push(k * Math.pow(10, e));
    return list.map((x) => +x.toPrecision(3));
  }

  function setupControls() {
    $("time").max = RUN ? steps - 1 : PHASES - 1;
    $("time").addEventListener("input", (e) => seek(+e.target.value));
    $("play").addEventListener("click", () => play(!S.playing));
    const list = RUN ? speeds() : [0.1, 0.25, 0.5, 1, 2];
    // A run plays in about ten seconds; a mode one period per 2 s.
    S.speed = RUN ? list.filter((x) => x <= Math.max(endTime / 10, list[0])).pop() : 1;
    S.speed = Math.min(S.speed, RUN ? 1 : 2);
    for (const x of list) {
      const o = document.createElement("option");
      o.value = x;
      o.textContent = x + "×";
      o.selected = x === S.speed;
      $("speed").appendChild(o);
    }
    $("speed").addEventListener("change", (e) => (S.speed = +e.target.value));
    $("mag").addEventListener("change", (e) => {
      const m = +e.target.value;
      if (isFinite(m) && m >= 0) setMagnification(m);
      else e.target.value = S.mag;
    });
    $("names").addEventListener("change", (e) => {
      S.names = e.target.checked;
      draw();
    });
    if (!RUN) {
      $("mode-box").hidden = false;
      $("mag-label").textContent = "amplitude a (m)";
      D.modes.forEach((m, k) => {
        const o = document.createElement("option");
        o.value = k;
        o.textContent = "mode " + (k + 1) + ": " + format(m.frequency_hz) + " Hz" + (m.rigid ? " (rigid-body)" : m.frequency_hz < 0 ? " (unstable)" : "");
        $("mode").appendChild(o);
      });
      $("mode").addEventListener("change", (e) => {
        S.mode = +e.target.value;
        fitView();
        draw();
      });
    } else if (G.beams.length === 0) {
      $("mag-box").hidden = true;
    }
    $("mag").value = S.mag;
    window.addEventListener("resize", () => {
      fitView();
      draw();
      charts.forEach((c) => c.u.setSize(chartSize()));
    });
  }

  function notes() {
    if (RUN) {
      const L = D.limits;
      $("summary").textContent = L.steps + " steps of " + format(D.run.step) + " s to t = " + format(D.run.end_time) + " s, computed in " + format(D.run.wall_time_s) + " s";
      let text = "Frames: " + L.frames + " of the run's " + (L.steps + 1) + " states, evenly spaced in steps (at most " + L.max_frames + "); charts: at most " + L.chart_points + " samples each (every bucket keeps its extremes).";
      if (G.beams.length) {
        text += " Beam deformation = displacement from the rigid motion that follows the beam's joints (its clamp's frame, the fit to its held points, or its mean axis); largest " + format(D.deformation.largest) + " m, drawn ×" + format(D.deformation.magnification) + " by default (" + Math.round(100 * D.deformation.share) + " % of the view, never below 1).";
      }
      $("notes").textContent = text;
    } else {
      $("summary").textContent = D.modes.length + " modes about the " + (D.about === "static" ? "static equilibrium" : "initial state");
      $("notes").textContent = "Each mode drawn as q0 + a sin(ωt) φ, φ normalised so that its largest position displacement is 1: a is that displacement (m), by default 10 % of the model's size. One period per 2 s at speed 1×.";
    }
  }

  // ------------------------------------------------------------ charts
  const charts = [];
  const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"];

  function chartSize() {
    const w = document.getElementById("charts").clientWidth - 24;
    return { width: Math.max(280, w >= 900 ? Math.floor(w / 2) - 16 : w), height: 210 };
  }

  const legend = (u, v) => (v == null ? "--" : format(v));

  function makeCharts() {
    if (!RUN) return;
    const box = $("charts");
    for (const c of D.charts) {
      const div = document.createElement("div");
      div.className = "chart";
      box.appendChild(div);
      const unit = c.unit ? " (" + c.unit + ")" : "";
      const opts = Object.assign(chartSize(), {
        title: c.title + unit,
        scales: { x: { time: false } },
        cursor: { drag: { x: false, y: false } },
        series: [{ label: "t (s)", value: legend }].concat(
          c.labels.map((l, i) => ({ label: l, stroke: COLORS[i % COLORS.length], width: 1.5, value: legend }))
        ),
        // Significant digits, not uPlot's three decimals (a 3.7e-4 J
        // energy read "0, -0, -0").
        axes: [{ label: "t (s)" }, { label: c.title + unit, size: 70, values: (u, ticks) => ticks.map(format) }],
      });
      const u = new uPlot(opts, [decode(c.t)].concat(c.series.map(decode)), div);
      const line = document.createElement("div");
      line.className = "now";
      u.over.appendChild(line);
      u.over.addEventListener("click", () => {
        const t = u.posToVal(u.cursor.left, "x");
        if (isFinite(t)) seekTime(t);
      });
      charts.push({ u: u, line: line });
    }
  }

  // ------------------------------------------------------------ self-test
  function canvasHash() {
    const px = ctx.getImageData(0, 0, canvas.width, canvas.height).data;
    let h = 0x811c9dc5;
    for (let i = 0; i < px.length; i++) h = Math.imul(h ^ px[i], 0x01000193);
    return (h >>> 0).toString(16);
  }

  function selftest(times) {
    play(false);
    setMagnification(1);
    const out = [];
    const slider = $("time");
    for (const t of times) {
      // Through the slider itself, as a user moves it.
      slider.value = RUN ? nearestFrame(t) : Math.round(t * PHASES) % PHASES;
      slider.dispatchEvent(new Event("input"));
      out.push({
        requested: t,
        time: S.time,
        frame: S.index,
        beams: drawn.beams,
        hash: canvasHash(),
      });
    }
    const result = { kind: D.kind, steps: out, quanta: D.quanta || null, charts: charts.length, errors: window.__viewerErrors.slice() };
    $("selftest").textContent = JSON.stringify(result);
  }

  // ------------------------------------------------------------ start
  const hash = new URLSearchParams(location.hash.slice(1));
  setupControls();
  notes();
  makeCharts();
  if (hash.has("mode") && !RUN) {
    S.mode = Math.max(0, Math.min(D.modes.length - 1, (+hash.get("mode") || 1) - 1));
    $("mode").value = S.mode;
  }
  const mag = parseFloat(hash.get("mag"));
  S.mag = isFinite(mag) && mag >= 0 ? mag : S.mag;
  $("mag").value = +S.mag.toPrecision(6);
  fitView();
  if (hash.has("selftest")) {
    selftest(hash.get("selftest").split(",").map(Number));
  } else if (hash.has("t")) {
    seekTime(+hash.get("t"));
  } else {
    seek(0);
    play(true);
  }
})();
