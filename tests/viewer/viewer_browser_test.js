// Browser test of the plan viewer: Debian's Chromium driven by npm playwright-core.
// usage: node viewer_browser_test.js PLAN_DIR [SCREENSHOT_DIR]
// Checks: the page loads from file:// with no console errors, the canvas is not blank, the step
// controls change what is drawn, the last step shows every part at its assembled pose, and each
// grasp or suction step draws its tool (the gripper's fingers and palm, the cup, its stem and
// flange) where the planner puts it, moving with the part; also on two pages made from the plan:
// one with both a grasp and a suction step, one without the plan's "gripper" and "suction"
// objects (an older plan: markers only).
'use strict';
const path = require('path');
const fs = require('fs');
const os = require('os');

let chromium;
try {
  ({ chromium } = require('playwright-core'));
} catch (e) {
  console.log('SKIP: npm playwright-core is not installed (npm install playwright-core)');
  process.exit(77);
}
const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
if (!fs.existsSync(executablePath)) {
  console.log(`SKIP: ${executablePath} not found (apt-get install chromium)`);
  process.exit(77);
}

const planDir = path.resolve(process.argv[2] || '.');
const shots = path.resolve(process.argv[3] || planDir);
const plan = JSON.parse(fs.readFileSync(path.join(planDir, 'plan.json'), 'utf8'));

function fail(message) {
  console.error('FAIL: ' + message);
  process.exitCode = 1;
}

// ---- small vector helpers (no three.js here: the expectations are computed independently) ----
const add = (a, b) => a.map((v, i) => v + b[i]);
const sub = (a, b) => a.map((v, i) => v - b[i]);
const scale = (a, s) => a.map((v) => v * s);
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const norm = (a) => Math.sqrt(dot(a, a));
const dist = (a, b) => norm(sub(a, b));
// Rotates v by the unit quaternion q = [x, y, z, w] (three.js order).
function rotate(q, v) {
  const [x, y, z, w] = q;
  const t = scale([y * v[2] - z * v[1], z * v[0] - x * v[2], x * v[1] - y * v[0]], 2);
  return add(add(v, scale(t, w)), [y * t[2] - z * t[1], z * t[0] - x * t[2], x * t[1] - y * t[0]]);
}
// Column `c` and the translation of a 4x4 row-major pose.
const column = (pose, c) => [pose[0][c], pose[1][c], pose[2][c]];

// The plan's suction cup for a contact: suction_cups[contact.cup].
function cupOf(plan, contact) {
  return Array.isArray(plan.suction_cups) ? plan.suction_cups[contact.cup || 0] : undefined;
}

// What the viewer must draw for a step's contact: 'gripper', 'suction' or null (markers only).
function expectedTool(plan, contact) {
  if (contact && contact.kind === 'grasp' && plan.gripper && contact.gripper_pose) return 'gripper';
  if (contact && contact.kind === 'suction' && cupOf(plan, contact) && contact.cup_pose) {
    return 'suction';
  }
  return null;
}

// Checks the tool entries of assembleViewer.state() for plan step k against the plan: the
// solids, their sizes, where they sit in the part frame (the planner's contact::GripperBoxes and
// contact::SuctionSolids, checked through the properties that define them) and that they follow
// the moving part. Returns the problems found.
function toolProblems(plan, k, state) {
  const step = plan.steps[k];
  const c = step.contact || {};
  const tools = state.tools || [];
  const problems = [];
  const want = expectedTool(plan, c);
  if (want === null) {
    if (tools.length) problems.push(`${tools.length} tool solids drawn for a ${c.kind} contact`);
    return problems;
  }
  const names = tools.map((t) => t.solid).join(',');
  const expectNames = want === 'gripper' ? 'finger,finger,palm' : 'cup,stem,flange';
  if (names !== expectNames || !tools.every((t) => t.tool === want)) {
    problems.push(`${want} step draws [${names}] (${tools.map((t) => t.tool)}), not [${expectNames}]`);
    return problems;
  }
  if (!tools.every((t) => t.visible)) problems.push('the tool is hidden');
  // The meshes' own extents (their geometry, in the solid's frame): a box's size, a cylinder
  // along its z.
  for (const t of tools) {
    const want = t.shape === 'box' ? t.size : [2 * t.radius, 2 * t.radius, t.length];
    const e = t.extent || [];
    if (!(e.length === 3 && want.every((v, i) => Math.abs(e[i] - v) < 1e-6 * (1 + norm(want))))) {
      problems.push(`the ${t.solid}'s mesh is ${e} across, not ${want}`);
    }
  }
  // Each solid follows the part: world = part pose applied to its part-frame pose.
  const part = state.poses[step.part];
  for (const t of tools) {
    const world = add(rotate(part.quaternion, t.position), part.position);
    const tol = 1e-6 * (1 + norm(part.position) + norm(t.position));
    if (!(dist(world, t.world_position) < tol)) {
      problems.push(`the ${t.solid} is ${dist(world, t.world_position)} from where the part carries it`);
    }
  }
  if (want === 'gripper') {
    const g = plan.gripper;
    const X = c.gripper_pose;
    const x = column(X, 0), y = column(X, 1), z = column(X, 2), o = column(X, 3);
    const L = Math.max(g.max_opening, g.finger_length) + norm(o);
    const tol = 1e-6 * L;
    const close = (a, b) => Math.abs(a - b) < tol;
    const inG = (p) => { const d = sub(p, o); return [dot(d, x), dot(d, y), dot(d, z)]; };
    for (const t of tools) {  // each box is aligned with G
      const axes = [[1, 0, 0], [0, 1, 0], [0, 0, 1]].map((e) => rotate(t.quaternion, e));
      if (!(dist(axes[0], x) < 1e-6 && dist(axes[1], y) < 1e-6 && dist(axes[2], z) < 1e-6)) {
        problems.push(`the ${t.solid} is not aligned with the gripper frame`);
      }
    }
    const [f0, f1, palm] = tools;
    const halfH = g.pad_height / 2;
    for (const f of [f0, f1]) {
      if (!(close(f.size[0], g.finger_thickness) && close(f.size[1], g.pad_width) &&
            close(f.size[2], g.finger_length))) {
        problems.push(`a finger is ${f.size}, not ${[g.finger_thickness, g.pad_width, g.finger_length]}`);
      }
      const cg = inG(f.position);  // the tip at +pad_height/2, centred in y
      if (!(close(cg[1], 0) && close(cg[2] + f.size[2] / 2, halfH))) {
        problems.push(`a finger's centre in G is ${cg}: not centred in y or its tip not at pad_height/2`);
      }
    }
    const c0 = inG(f0.position), c1 = inG(f1.position);
    if (!(c0[0] < c1[0])) problems.push('finger 0 is not on the −x side of the closing axis');
    // The pads' inner faces clear each contact's tangent plane by the standoff at the closest of
    // their four corners, were the contact at the pad's farthest corner from it (the set-back
    // allows for |offset| either way: with the pads offset in y or z, the closest corner clears
    // it by that much more); the pad on the side G's origin is shifted to (over a concave spot)
    // stands 2 |shift| further back.
    const inner = [c0[0] + f0.size[0] / 2, c1[0] - f1.size[0] / 2];
    const mid = scale(add(c.points[0], c.points[1]), 0.5);
    let shift = -dot(sub(mid, o), x);
    if (Math.abs(shift) < 1e-6 * g.standoff) shift = 0;
    for (let i = 0; i < 2; ++i) {
      let clearance = Infinity;
      for (const a of [-1, 1]) {
        for (const b of [-1, 1]) {
          const corner = add(add(add(o, scale(x, inner[i])), scale(y, a * g.pad_width / 2)),
                             scale(z, b * halfH));
          clearance = Math.min(clearance, dot(c.normals[i], sub(corner, c.points[i])));
        }
      }
      const n = c.normals[i];
      const cos = Math.abs(dot(x, n));
      const back = 2 * Math.max(0, i === 0 ? -shift : shift);
      const oy = dot(y, sub(c.points[i], o)), oz = dot(z, sub(c.points[i], o));
      const ny = dot(y, n), nz = dot(z, n);
      const want = g.standoff + back * cos + Math.abs(ny * oy) - ny * oy + Math.abs(nz * oz) - nz * oz;
      const grazing = cos < 1e-3;  // TangentSetBack clamps cos θ there: only more clearance
      if (!(clearance > want - tol) || (!grazing && !(Math.abs(clearance - want) < tol))) {
        problems.push(`pad ${i} clears its contact's tangent plane by ${clearance}, not ${want} ` +
                      `(standoff ${g.standoff}, set back ${back} more)`);
      }
    }
    // The palm: behind the fingers, across both.
    const cp = inG(palm.position);
    if (!(close(palm.size[1], g.pad_width) && close(palm.size[2], g.palm_thickness))) {
      problems.push(`the palm is ${palm.size}`);
    }
    if (!(close(cp[1], 0) && close(cp[0], 0) &&
          close(cp[2] + palm.size[2] / 2, halfH - g.finger_length))) {
      problems.push(`the palm's centre in G is ${cp}, not behind the fingers`);
    }
    const span = Math.max(g.max_opening / 2, -inner[0], inner[1]) + g.finger_thickness;
    if (!close(palm.size[0], 2 * span)) problems.push(`the palm is ${palm.size[0]} wide, not ${2 * span}`);
  } else {
    const cup = cupOf(plan, c);
    const n = c.normal;
    const L = cup.stem_length + cup.cup_height + norm(c.point);
    const tol = 1e-6 * L;
    const begin = cup.compliance + cup.standoff;
    const expect = [['cup', cup.cup_radius, cup.cup_height, begin],
                    ['stem', cup.stem_radius, cup.stem_length, begin + cup.cup_height],
                    ['flange', cup.flange_radius, cup.flange_thickness,
                     begin + cup.cup_height + cup.stem_length]];
    tools.forEach((t, i) => {
      const [solid, radius, length, from] = expect[i];
      if (!(Math.abs(t.radius - radius) < tol && Math.abs(t.length - length) < tol)) {
        problems.push(`the ${solid} is r ${t.radius} × ${t.length}, not r ${radius} × ${length}`);
      }
      // Along the outward normal, from `from` to `from + length` behind the contact.
      const centre = add(c.point, scale(n, from + length / 2));
      if (!(dist(t.position, centre) < tol)) {
        problems.push(`the ${solid} is centred ${dist(t.position, centre)} from where the plan puts it`);
      }
      if (!(dist(rotate(t.quaternion, [0, 0, 1]), scale(n, -1)) < 1e-6)) {
        problems.push(`the ${solid}'s axis is not along the contact's normal`);
      }
    });
  }
  return problems;
}

function expectedLabels(plan, contact) {
  const c = contact || {};
  const p = (v) => (v === undefined || v === null || Number.isNaN(v) ? '–' : Number(v).toPrecision(3));
  if (c.kind === 'grasp') return ['two-finger grasp', 'ε = ' + p(c.quality)];
  if (c.kind === 'suction') return ['suction cup', 'utilisation ' + p(c.utilisation)];
  if (c.kind === 'push') return ['push point', 'residual ' + p(c.residual)];
  return null;
}

// Pixel statistics of the WebGL canvas: how many pixels differ from the background.
const pixelStats = (page) => page.evaluate(() => {
  const c = document.querySelector('#view canvas');
  const copy = document.createElement('canvas');
  copy.width = c.width; copy.height = c.height;
  const ctx = copy.getContext('2d');
  ctx.drawImage(c, 0, 0);
  const d = ctx.getImageData(0, 0, copy.width, copy.height).data;
  let lit = 0, hash = 0;
  for (let i = 0; i < d.length; i += 4) {
    if (Math.abs(d[i] - 0x1e) + Math.abs(d[i + 1] - 0x22) + Math.abs(d[i + 2] - 0x26) > 24) ++lit;
    hash = (hash * 31 + d[i] + 7 * d[i + 1] + 13 * d[i + 2]) >>> 0;
  }
  return { lit: lit / (d.length / 4), hash };
});

// Opens a viewer page and waits until it is ready; console errors go to `errors`.
async function openPage(browser, dir, errors, viewport = { width: 960, height: 640 }) {
  const page = await browser.newPage({ viewport });
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('requestfailed', (r) => errors.push('request failed: ' + r.url()));
  await page.goto('file://' + path.join(dir, 'index.html'));
  await page.waitForFunction(() => document.body.dataset.ready === '1', null, { timeout: 30000 });
  return page;
}

// Every step of `plan` on `page`: the panel's contact and quality labels, and the tool drawn at
// the points `ts` of the path (toolProblems); at the first step of each tool, the "tool" checkbox
// hides it and the picture changes (so the tool is drawn, not only listed). Returns how many
// steps drew each tool. (Each view is a SwiftShader render, a few tenths of a second.)
async function checkSteps(page, plan, name, ts) {
  const drawn = { gripper: 0, suction: 0 };
  const toggled = {};
  for (let k = 0; k < plan.steps.length; ++k) {
    const contact = plan.steps[k].contact;
    let got;
    for (const t of ts) {
      const state = await page.evaluate(([k, t]) => {
        window.assembleViewer.show(k + 1, t);
        const s = window.assembleViewer.state();
        s.labels = ['contact-label', 'quality-label'].map((id) => document.getElementById(id).textContent);
        return s;
      }, [k, t]);
      for (const p of toolProblems(plan, k, state)) fail(`${name} step ${k + 1} at t = ${t}: ${p}`);
      got = state.labels;
    }
    const want = expectedTool(plan, contact);
    if (want) ++drawn[want];
    const labels = expectedLabels(plan, contact);
    if (labels) {
      if (got[0] !== labels[0] || got[1] !== labels[1]) {
        fail(`${name} step ${k + 1} (${contact.kind}) panel says "${got.join('", "')}", not "${labels.join('", "')}"`);
      }
    }
    if (want && !toggled[want]) {
      // Somewhere along the path (the tool may be behind other parts at one point of it).
      toggled[want] = true;
      if (!(await page.$('#show-tools'))) {
        fail(`${name}: the page has no "tool" checkbox`);
        continue;
      }
      let changes = 0;
      for (const t of [0.5, 0.25, 0.75, 0, 1]) {
        await page.evaluate(([k, t]) => window.assembleViewer.show(k + 1, t), [k, t]);
        const shown = await pixelStats(page);
        await page.click('#show-tools');
        const state = await page.evaluate(() => window.assembleViewer.state());
        const hidden = await pixelStats(page);
        await page.click('#show-tools');
        const again = await pixelStats(page);
        if (state.tools.some((x) => x.visible)) {
          fail(`${name} step ${k + 1}: the tool checkbox does not hide the ${want}`);
        }
        if (again.hash !== shown.hash) fail(`${name} step ${k + 1}: the ${want} does not come back`);
        if (hidden.hash !== shown.hash) { ++changes; break; }
      }
      if (!changes) fail(`${name} step ${k + 1}: the ${want} does not show in the picture`);
    }
  }
  return drawn;
}

// The part-frame bounding box of a part's mesh in plan-data.js.
function partBox(data, id) {
  const m = data.meshes[id].positions;
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < m.length; i += 3) {
    for (let a = 0; a < 3; ++a) { lo[a] = Math.min(lo[a], m[i + a]); hi[a] = Math.max(hi[a], m[i + a]); }
  }
  return { lo, hi, centre: scale(add(lo, hi), 0.5), diagonal: dist(lo, hi) };
}

const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const unit = (a) => scale(a, 1 / norm(a));
// A 4x4 row-major pose from three axes (columns) and an origin.
const poseOf = (x, y, z, o) => [[x[0], y[0], z[0], o[0]], [x[1], y[1], z[1], o[1]],
                                [x[2], y[2], z[2], o[2]], [0, 0, 0, 1]];

// The plan of `data` (plan-data.js's object) with four more steps, copies of its last (the same
// part and path) held by made-up contacts about the part's bounding box: a grasp with tilted
// normals and the pads offset in y and z, two grasps whose frame is shifted along the closing
// axis, one way and the other (a pad set back over a concave spot), and a suction cup on a
// tilted normal. The viewer draws what the
// plan says (it need not hold); tools the plan lacks are added, scaled to the parts.
function mixedPlan(data) {
  const out = JSON.parse(JSON.stringify(data));
  const plan = out.plan;
  const D = Math.max(...Object.keys(out.meshes).map((id) => partBox(out, id).diagonal));
  if (!plan.gripper) {
    plan.gripper = { max_opening: 0.4 * D, min_opening: 0.01 * D, pad_width: 0.05 * D,
                     pad_height: 0.05 * D, finger_thickness: 0.015 * D, finger_length: 0.25 * D,
                     palm_thickness: 0.04 * D, standoff: 1e-3 * D };
  }
  if (!Array.isArray(plan.suction_cups)) plan.suction_cups = [];
  if (!plan.suction_cups.length) {
    plan.suction_cups.push({ cup_radius: 0.03 * D, cup_height: 0.02 * D, compliance: 0.003 * D,
                     stem_radius: 0.006 * D, stem_length: 0.2 * D, flange_radius: 0.03 * D,
                     flange_thickness: 0.02 * D, standoff: 1e-3 * D, rated_force: 50, mu: 0.5,
                     safety_factor: 2 });
  }
  const last = plan.steps[plan.steps.length - 1];
  const b = partBox(out, last.part);
  const g = plan.gripper;
  // Across the part's x extent at its centre: x the closing axis, approach z tilted off −z.
  const p0 = [b.lo[0], b.centre[1], b.centre[2]], p1 = [b.hi[0], b.centre[1], b.centre[2]];
  const mid = scale(add(p0, p1), 0.5);
  const x = [1, 0, 0], z = unit([0, 0.3, -1]), y = cross(z, x);
  const normals = [unit([-1, 0.15, 0.1]), unit([1, 0.1, -0.15])];
  const offset = [0.2 * g.pad_width, 0.3 * g.pad_height];  // the contacts off the pads' centres
  const grasp = (o) => ({ kind: 'grasp', mu: 0.5, points: [p0, p1], normals, quality: 0.0123,
                          gripper_pose: poseOf(x, y, z, o) });
  const withOffset = sub(sub(mid, scale(y, offset[0])), scale(z, offset[1]));
  // Shifted towards contact 1, and (contacts wider apart than the hand opens, so the palm is
  // wider than the opening too) towards contact 0.
  const shifted = add(mid, scale(x, 0.4 * g.standoff + 0.01 * (p1[0] - p0[0])));
  const w0 = sub(mid, scale(x, 0.6 * g.max_opening)), w1 = add(mid, scale(x, 0.6 * g.max_opening));
  const wide = { kind: 'grasp', mu: 0.5, points: [w0, w1], normals, quality: 0.0123,
                 gripper_pose: poseOf(x, y, z, sub(mid, scale(x, 0.5 * g.standoff))) };
  // On the top of the box, the cup frame's z = −normal.
  const n = unit([0.2, -0.3, 1]);
  const cz = scale(n, -1), cx = unit(cross([0, 1, 0], cz)), cy = cross(cz, cx);
  const p = [b.centre[0], b.centre[1], b.hi[2]];
  const suction = { kind: 'suction', mu: 0.5, point: p, normal: n, quality: 0.37,
                    utilisation: 0.63, cup_pose: poseOf(cx, cy, cz, p) };
  for (const contact of [grasp(withOffset), grasp(shifted), wide, suction]) {
    plan.steps.push(Object.assign(JSON.parse(JSON.stringify(last)), { contact }));
  }
  // The last step is regrasped: put down where it rests, turned, held by the first grasp.
  const regrasped = plan.steps[plan.steps.length - 1];
  const resting = plan.assembly.parts.find((p) => p.id === regrasped.part).resting_pose;
  regrasped.regrasp = { placement: resting, path: [resting, resting],
                        contact: JSON.parse(JSON.stringify(grasp(withOffset))) };
  plan.tools = ['gripper', 'suction'];
  return out;
}

// A copy of the viewer page in a new folder with another plan-data.js.
function writePage(dir, data) {
  fs.mkdirSync(dir, { recursive: true });
  for (const name of ['index.html', 'viewer.js', 'three.min.js', 'OrbitControls.js']) {
    fs.copyFileSync(path.join(planDir, name), path.join(dir, name));
  }
  fs.writeFileSync(path.join(dir, 'plan-data.js'),
                   'window.ASSEMBLE_PLAN = ' + JSON.stringify(data) + ';\n');
}

function readPlanData(dir) {
  const text = fs.readFileSync(path.join(dir, 'plan-data.js'), 'utf8');
  const prefix = 'window.ASSEMBLE_PLAN = ';
  const start = text.indexOf(prefix);
  if (start < 0) throw new Error('plan-data.js holds no window.ASSEMBLE_PLAN');
  const body = text.slice(start + prefix.length);
  return JSON.parse(body.slice(0, body.lastIndexOf(';')));
}

// Mean absolute difference of two PNG screenshots' bytes is a poor metric; compare decoded
// pixels through the page instead (canvas readback), see pixelStats above.
(async () => {
  const browser = await chromium.launch({
    executablePath, headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
           '--disable-background-networking', '--disable-component-update', '--disable-sync',
           '--no-first-run', '--allow-file-access-from-files'],
  });
  try {
    const errors = [];
    const page = await openPage(browser, planDir, errors);
    const stepCount = await page.evaluate(() => window.assembleViewer.stepCount);
    if (stepCount !== plan.steps.length) fail(`viewer has ${stepCount} steps, plan ${plan.steps.length}`);

    const blueprint = await pixelStats(page);
    await page.screenshot({ path: path.join(shots, 'browser_blueprint.png') });
    if (!(blueprint.lit > 0.02)) fail(`canvas looks blank (${(100 * blueprint.lit).toFixed(2)} % lit)`);

    // Next step: the picture changes and the panel names the step's part.
    await page.click('#next');
    const first = await pixelStats(page);
    const firstPart = await page.textContent('#part-label');
    if (first.hash === blueprint.hash) fail('the next button did not change the picture');
    if (firstPart !== plan.steps[0].part) fail(`step 1 panel says ${firstPart}, plan ${plan.steps[0].part}`);

    // Slider to a middle step, mid-path.
    if (stepCount >= 2) {
      await page.evaluate(() => window.assembleViewer.show(2, 0.5));
      const mid = await pixelStats(page);
      await page.screenshot({ path: path.join(shots, 'browser_step2.png') });
      if (mid.hash === first.hash) fail('moving to step 2 did not change the picture');
    }

    // The last step, at its end: every part at its assembled pose.
    await page.fill('#step-slider', String(stepCount));
    await page.dispatchEvent('#step-slider', 'input');
    const state = await page.evaluate(() => window.assembleViewer.state());
    if (state.step !== stepCount) fail(`slider went to ${state.step}, not ${stepCount}`);
    for (const part of plan.assembly.parts) {
      const p = state.poses[part.id].position;
      const t = [part.assembled_pose[0][3], part.assembled_pose[1][3], part.assembled_pose[2][3]];
      const d = Math.hypot(p[0] - t[0], p[1] - t[1], p[2] - t[2]);
      if (!(d < 1e-6 * (1 + Math.hypot(...t)))) fail(`part ${part.id} is ${d} from its assembled pose`);
    }
    await page.screenshot({ path: path.join(shots, 'browser_last.png') });

    // A part that waits in a holder: the panel says so at its step, the legend has the holder.
    const heldIndex = plan.steps.findIndex((step) => plan.assembly.parts.some(
        (part) => part.id === step.part && part.resting_status === 'in a holder'));
    if (heldIndex >= 0) {
      await page.evaluate((k) => window.assembleViewer.show(k + 1, 0), heldIndex);
      const rests = await page.textContent('#rest-label');
      if (!rests.includes('holder')) fail(`a held part's step says it rests "${rests}"`);
      if (!(await page.$('#holder-key'))) fail('a plan with a held part has no holder in the legend');
    }

    // Each step's tool and labels, on the plan as it is.
    const drawn = await checkSteps(page, plan, 'plan', [0.5, 1]);

    // Play runs the animation forward.
    await page.evaluate(() => window.assembleViewer.show(0, 1));
    await page.click('#play');
    await page.waitForTimeout(1500);
    const playing = await page.evaluate(() => window.assembleViewer.state());
    if (!(playing.step >= 1)) fail('play did not advance');
    if ((await page.textContent('#play')) !== 'pause') fail('play button does not show pause');

    await page.close();

    // Two pages made from the plan: one with both tools (a grasp and a suction step), and the
    // same without the "gripper" and "suction" objects, as an older plan has (markers only).
    const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'viewer-tools-'));
    let mixedDrawn = null;
    try {
      const mixed = mixedPlan(readPlanData(planDir));
      {
        writePage(path.join(tmp, 'mixed'), mixed);
        // Smaller: each view is rendered in software.
        const small = { width: 640, height: 420 };
        const mixedPage = await openPage(browser, path.join(tmp, 'mixed'), errors, small);
        mixedDrawn = await checkSteps(mixedPage, mixed.plan, 'both tools', [0.5]);
        if (!(mixedDrawn.gripper >= 1 && mixedDrawn.suction >= 1)) {
          fail(`the page with both tools drew ${JSON.stringify(mixedDrawn)} tool steps`);
        }
        const legend = await mixedPage.textContent('#legend');
        if (!legend.includes('gripper') || !legend.includes('suction cup')) {
          fail(`the legend of a plan with both tools says "${legend}"`);
        }
        const k = mixed.plan.steps.findIndex((step) => step.contact.kind === 'suction');
        await mixedPage.evaluate((k) => window.assembleViewer.show(k + 1, 0.5), k);
        await mixedPage.screenshot({ path: path.join(shots, 'browser_suction.png') });
        // The regrasp step (mixedPlan's last): the ghost at its placement with the hold that
        // turned it there, and the panel says so; the step's own tool is drawn as before.
        const r = mixed.plan.steps.length - 1;
        const regrasp = await mixedPage.evaluate((r) => {
          window.assembleViewer.show(r + 1, 0.5);
          const state = window.assembleViewer.state();
          return { tools: state.tools.length, regrasp_tools: state.regrasp_tools.length,
                   rest: document.getElementById('rest-label').textContent };
        }, r);
        if (!(regrasp.regrasp_tools >= 1) || !(regrasp.tools >= 1) ||
            !regrasp.rest.includes('regrasped')) {
          fail(`the regrasp step drew ${JSON.stringify(regrasp)}`);
        }
        await mixedPage.close();

        const old = JSON.parse(JSON.stringify(mixed));
        delete old.plan.gripper;
        delete old.plan.suction_cups;
        delete old.plan.tools;
        writePage(path.join(tmp, 'old'), old);
        const oldPage = await openPage(browser, path.join(tmp, 'old'), errors, small);
        const oldDrawn = await checkSteps(oldPage, old.plan, 'older plan', [1]);
        if (oldDrawn.gripper || oldDrawn.suction) fail('an older plan expects tools');
        if ((await oldPage.$('#gripper-key')) || (await oldPage.$('#suction-key'))) {
          fail('the legend of an older plan names a tool');
        }
        await oldPage.close();
      }
    } finally {
      fs.rmSync(tmp, { recursive: true, force: true });
    }

    if (errors.length) fail('console errors:\n  ' + errors.join('\n  '));
    if (!process.exitCode) {
      console.log(`PASS: ${stepCount} steps, ${(100 * blueprint.lit).toFixed(1)} % of the canvas ` +
                  `lit; tools drawn at ${drawn.gripper} grasp and ${drawn.suction} suction steps` +
                  (mixedDrawn ? ` (${mixedDrawn.gripper} and ${mixedDrawn.suction} with both tools)` : ''));
    }
  } finally {
    await browser.close();
  }
})().catch((e) => { fail(String(e && e.stack || e)); });
