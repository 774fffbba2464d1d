// Reads the scene of a `hil run --record` file of a run in fixtures/worlds/bimanual.yaml with
// the official MCAP reader (@mcap/core) and checks it independently of the C++ side:
//   - the channels /scene/transforms, /scene/transforms_static (foxglove.FrameTransforms) and
//     /scene/bodies, /scene/contacts (foxglove.SceneUpdate), schema encoding "jsonschema",
//     message encoding "json";
//   - every scene message validates against Foxglove's published JSON schema, transcribed below
//     from foxglove/schemas (schemas/jsonschema/FrameTransforms.json, SceneUpdate.json and the
//     types they inline: FrameTransform, SceneEntity, SceneEntityDeletion, Pose, Vector3,
//     Quaternion, Point3, Color, KeyValuePair, time, duration, the Arrow, Cube, Sphere,
//     Cylinder, Line, TriangleList, Text and Model primitives), checked more strictly than the
//     published one (which requires nothing): every field of the type present, none unknown;
//     and against the schema the file itself carries, whose every field must be one of the
//     published ones with the published type;
//   - the moving transforms at RATE: ceil(SECONDS * RATE) messages on the scene's tick grid,
//     each message's timestamps equal to its log time, the same frames in each, unit
//     quaternions; the static frames and the shapes at t = 0 and again each second, unchanged;
//   - the URDFs are attachments (read back with their CRC checked) equal to the fixture files;
//   - poses, against numbers worked out here: every arm link of both stations (links joined by
//     fixed joints and the 7 arm joints) against forward kinematics of the attached URDF at the
//     joint state recorded at the same instant (/<station>/<side>/arm/q), at three instants;
//     the world file's objects at t = 0 at the poses the world file gives them;
//   - shapes: the table, ball and can entities have the world file's sizes;
//   - contacts: once the cube has settled on the table, the contact points under it are on the
//     table top (z = 0.72 m) within its footprint and their normal forces add up to its weight
//     (0.2 kg * 9.81 m/s^2, within 1 %).
// Usage: node check_scene.mjs FILE.mcap SECONDS RATE_HZ FIXTURE_URDF_DIR [realtime]
// With "realtime" (the world loop samples the scene, the supervisor writes it; a sample that finds
// no free slot is lost and counted) up to 2 % of the grid's instants may be missing, and the
// forward-kinematics instants are those where the supervisor also recorded q.
import { open, readFile } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";

const [file, secondsText, rateText, urdfDir, mode] = process.argv.slice(2);
const seconds = Number(secondsText), rate = Number(rateText), realtime = mode === "realtime";
let failed = 0;
const fail = (what) => { failed += 1; if (failed <= 20) console.error(`FAIL: ${what}`); };

// ---- a small JSON Schema validator (the keywords Foxglove's schemas use) -------------------
function validate(schema, value, path, errors, strict) {
  const t = schema.type;
  const typeOk = {
    object: () => value !== null && typeof value === "object" && !Array.isArray(value),
    array: () => Array.isArray(value),
    number: () => typeof value === "number" && Number.isFinite(value),
    integer: () => Number.isInteger(value),
    string: () => typeof value === "string",
    boolean: () => typeof value === "boolean",
  };
  if (t !== undefined && !typeOk[t]()) { errors.push(`${path}: not ${t}: ${JSON.stringify(value)}`); return; }
  if (schema.oneOf) {
    const n = schema.oneOf.filter((s) => (s.const !== undefined ? s.const === value : true)).length;
    if (n !== 1) errors.push(`${path}: ${JSON.stringify(value)} matches ${n} of oneOf`);
  }
  if (schema.minimum !== undefined && value < schema.minimum) errors.push(`${path}: ${value} < ${schema.minimum}`);
  if (schema.maximum !== undefined && value > schema.maximum) errors.push(`${path}: ${value} > ${schema.maximum}`);
  if (t === "object" && schema.properties) {
    for (const [k, s] of Object.entries(schema.properties)) {
      if (k in value) validate(s, value[k], `${path}.${k}`, errors, strict);
      else if (strict || (schema.required || []).includes(k)) errors.push(`${path}: no '${k}'`);
    }
    if (strict) {
      for (const k of Object.keys(value)) {
        if (!(k in schema.properties)) errors.push(`${path}: unknown field '${k}'`);
      }
    }
  }
  if (t === "array" && schema.items) value.forEach((v, i) => validate(schema.items, v, `${path}[${i}]`, errors, strict));
}

// ---- Foxglove's published schemas, transcribed (field names and types) -------------------------
const num = { type: "number" };
const obj = (title, properties) => ({ type: "object", title, properties });
const arr = (items) => ({ type: "array", items });
const nums = (title, keys) => obj(title, Object.fromEntries(keys.map((k) => [k, num])));
const time = obj("time", { sec: { type: "integer", minimum: 0 }, nsec: { type: "integer", minimum: 0, maximum: 999999999 } });
const duration = obj("duration", { sec: { type: "integer" }, nsec: { type: "integer", minimum: 0, maximum: 999999999 } });
const vector3 = nums("foxglove.Vector3", ["x", "y", "z"]);
const point3 = nums("foxglove.Point3", ["x", "y", "z"]);
const quaternion = nums("foxglove.Quaternion", ["x", "y", "z", "w"]);
const color = nums("foxglove.Color", ["r", "g", "b", "a"]);
const pose = obj("foxglove.Pose", { position: vector3, orientation: quaternion });
const indices = arr({ type: "integer", minimum: 0 });
const FrameTransforms = obj("foxglove.FrameTransforms", {
  transforms: arr(obj("foxglove.FrameTransform", {
    timestamp: time, parent_frame_id: { type: "string" }, child_frame_id: { type: "string" },
    translation: vector3, rotation: quaternion,
  })),
});
const SceneUpdate = obj("foxglove.SceneUpdate", {
  deletions: arr(obj("foxglove.SceneEntityDeletion", {
    timestamp: time, type: { oneOf: [{ const: 0 }, { const: 1 }] }, id: { type: "string" },
  })),
  entities: arr(obj("foxglove.SceneEntity", {
    timestamp: time, frame_id: { type: "string" }, id: { type: "string" }, lifetime: duration,
    frame_locked: { type: "boolean" },
    metadata: arr(obj("foxglove.KeyValuePair", { key: { type: "string" }, value: { type: "string" } })),
    arrows: arr(obj("foxglove.ArrowPrimitive", { pose, shaft_length: num, shaft_diameter: num, head_length: num, head_diameter: num, color })),
    cubes: arr(obj("foxglove.CubePrimitive", { pose, size: vector3, color })),
    spheres: arr(obj("foxglove.SpherePrimitive", { pose, size: vector3, color })),
    cylinders: arr(obj("foxglove.CylinderPrimitive", { pose, size: vector3, bottom_scale: num, top_scale: num, color })),
    lines: arr(obj("foxglove.LinePrimitive", {
      type: { oneOf: [{ const: 0 }, { const: 1 }, { const: 2 }] }, pose, thickness: num,
      scale_invariant: { type: "boolean" }, points: arr(point3), color, colors: arr(color), indices,
    })),
    triangles: arr(obj("foxglove.TriangleListPrimitive", { pose, points: arr(point3), color, colors: arr(color), indices })),
    texts: arr(obj("foxglove.TextPrimitive", { pose, billboard: { type: "boolean" }, font_size: num, scale_invariant: { type: "boolean" }, color, text: { type: "string" } })),
    models: arr(obj("foxglove.ModelPrimitive", {
      pose, scale: vector3, color, override_color: { type: "boolean" }, url: { type: "string" },
      media_type: { type: "string" }, data: { type: "string" },
    })),
  })),
});
const published = { "foxglove.FrameTransforms": FrameTransforms, "foxglove.SceneUpdate": SceneUpdate };

// Every property path of the file's schema must be in the published one, with its type. The
// published enums (oneOf of consts) may be written as an integer range.
function sameFields(mine, theirs, path) {
  if (!theirs) { fail(`file schema ${path}: not a field of Foxglove's schema`); return; }
  const theirType = theirs.type ?? (theirs.oneOf ? "integer" : undefined);
  if (mine.type !== theirType) fail(`file schema ${path}: type ${mine.type}, Foxglove's ${theirType}`);
  for (const [k, s] of Object.entries(mine.properties ?? {})) sameFields(s, theirs.properties?.[k], `${path}.${k}`);
  if (mine.items) sameFields(mine.items, theirs.items, `${path}[]`);
}

// ---- the file ---------------------------------------------------------------------------------
const handle = await open(file, "r");
const readable = {
  size: async () => BigInt((await handle.stat()).size),
  read: async (offset, length) => {
    const buf = new Uint8Array(Number(length));
    await handle.read(buf, 0, Number(length), Number(offset));
    return buf;
  },
};
const reader = await McapIndexedReader.Initialize({ readable });
const byTopic = new Map([...reader.channelsById.values()].map((c) => [c.topic, c]));
const expectTopics = {
  "/scene/transforms": "foxglove.FrameTransforms", "/scene/transforms_static": "foxglove.FrameTransforms",
  "/scene/bodies": "foxglove.SceneUpdate", "/scene/contacts": "foxglove.SceneUpdate",
};
const fileSchemas = new Map();
for (const [topic, name] of Object.entries(expectTopics)) {
  const ch = byTopic.get(topic);
  if (!ch) { fail(`no channel ${topic}`); continue; }
  const schema = reader.schemasById.get(ch.schemaId);
  if (schema.name !== name) fail(`${topic}: schema ${schema.name}, expected ${name}`);
  if (schema.encoding !== "jsonschema") fail(`${topic}: schema encoding ${schema.encoding}`);
  if (ch.messageEncoding !== "json") fail(`${topic}: message encoding ${ch.messageEncoding}`);
  const doc = JSON.parse(new TextDecoder().decode(schema.data));
  if (doc.title !== name) fail(`${topic}: schema title ${doc.title}`);
  sameFields(doc, published[name], name);
  fileSchemas.set(topic, doc);
}
if (failed > 0) process.exit(1);

const messages = new Map(Object.keys(expectTopics).map((t) => [t, []]));
const q = new Map();  // "<station>/<side>" -> Map(logTime -> q)
const qTopics = ["/avatar/right/arm/q", "/avatar/left/arm/q", "/operator/right/arm/q", "/operator/left/arm/q"];
let validated = 0;
for await (const m of reader.readMessages({ topics: [...Object.keys(expectTopics), ...qTopics] })) {
  const topic = reader.channelsById.get(m.channelId).topic;
  const value = JSON.parse(new TextDecoder().decode(m.data));
  if (qTopics.includes(topic)) {
    const arm = topic.split("/").slice(1, 3).join("/");
    if (!q.has(arm)) q.set(arm, new Map());
    q.get(arm).set(m.logTime, value.value);
    continue;
  }
  for (const [schema, strict] of [[published[expectTopics[topic]], true], [fileSchemas.get(topic), false]]) {
    const errors = [];
    validate(schema, value, topic, errors, strict);
    if (errors.length) fail(`${topic} at ${m.logTime} ns (${strict ? "published" : "file's"} schema): ${errors.slice(0, 3).join("; ")}`);
  }
  validated += 1;
  messages.get(topic).push({ t: m.logTime, value });
}

// ---- the moving transforms: rate, times, frames ------------------------------------------------
const period = BigInt(Math.round(1000 / rate)) * 1_000_000n;
const moving = messages.get("/scene/transforms");
const expected = Math.ceil((seconds * 1e9) / Number(period) - 1e-6);
if (realtime ? moving.length < 0.98 * expected || moving.length > expected : moving.length !== expected) {
  fail(`${moving.length} transform messages, expected ${expected} (${seconds} s at ${rate} Hz)`);
}
const tsNs = (ts) => BigInt(ts.sec) * 1_000_000_000n + BigInt(ts.nsec);
const frameNames = moving.length ? moving[0].value.transforms.map((f) => f.child_frame_id) : [];
moving.forEach(({ t, value }, i) => {
  if (!realtime && t !== BigInt(i) * period) fail(`transforms ${i} at ${t} ns, expected ${BigInt(i) * period}`);
  if (realtime && (t % period !== 0n || (i > 0 && t <= moving[i - 1].t))) fail(`transforms ${i} at ${t} ns: off the scene's grid or out of order`);
  const names = value.transforms.map((f) => f.child_frame_id);
  if (names.join() !== frameNames.join()) fail(`transforms at ${t} ns: other frames`);
  for (const f of value.transforms) {
    if (tsNs(f.timestamp) !== t) fail(`${f.child_frame_id} stamped ${tsNs(f.timestamp)} in a message logged at ${t}`);
    if (f.parent_frame_id !== "world") fail(`${f.child_frame_id}: parent ${f.parent_frame_id}`);
    const r = f.rotation;
    if (Math.abs(Math.hypot(r.x, r.y, r.z, r.w) - 1) > 1e-8) fail(`${f.child_frame_id} at ${t}: |q| = ${Math.hypot(r.x, r.y, r.z, r.w)}`);
  }
});
// The static frames and the shapes: at t = 0 and again at the first scene instant of each
// second after it, each time the same text as at t = 0.
const wholeSeconds = Math.ceil(seconds - 1e-9);
for (const topic of ["/scene/transforms_static", "/scene/bodies"]) {
  const list = messages.get(topic);
  if (!realtime && list.length !== wholeSeconds) fail(`${list.length} ${topic} messages, expected ${wholeSeconds}`);
  if (realtime && (list.length < wholeSeconds - 1 || list.length > wholeSeconds)) fail(`${list.length} ${topic} messages`);
  if (list[0]?.t !== 0n) fail(`${topic}: the first message is not at t = 0`);
  list.forEach(({ t, value }, k) => {
    const second = BigInt(k) * 1_000_000_000n;
    if (t < second || t >= second + period + (realtime ? 1_000_000_000n : 0n)) fail(`${topic} ${k} at ${t} ns`);
    if (JSON.stringify(value) !== JSON.stringify(list[0].value)) fail(`${topic} at ${t} ns differs from t = 0`);
  });
}
const statics = messages.get("/scene/transforms_static");
const frames = new Map();  // name -> {translation, rotation} at t = 0
for (const f of [...(statics[0]?.value.transforms ?? []), ...(moving[0]?.value.transforms ?? [])]) {
  if (frames.has(f.child_frame_id)) fail(`frame ${f.child_frame_id} twice`);
  frames.set(f.child_frame_id, f);
}

// ---- attachments ---------------------------------------------------------------------------------
const attached = new Map();
for await (const a of reader.readAttachments()) attached.set(a.name, a);
for (const [name, fixture] of [["avatar.urdf", "avatar.urdf"], ["operator.urdf", "operator_initial.urdf"]]) {
  const a = attached.get(name);
  if (!a) { fail(`no attachment ${name}`); continue; }
  if (a.mediaType !== "application/xml") fail(`${name}: media type ${a.mediaType}`);
  const want = new Uint8Array(await readFile(`${urdfDir}/${fixture}`));
  if (a.data.length !== want.length || !a.data.every((b, i) => b === want[i])) fail(`${name} differs from ${fixture}`);
}
if (attached.size !== 2) fail(`${attached.size} attachments, expected 2`);

// ---- forward kinematics of the attached URDFs --------------------------------------------------
const mul = (A, B) => A.map((row, i) => B[0].map((_, j) => row.reduce((s, _, k) => s + A[i][k] * B[k][j], 0)));
const translate = ([x, y, z]) => [[1, 0, 0, x], [0, 1, 0, y], [0, 0, 1, z], [0, 0, 0, 1]];
function rpy([r, p, y]) {  // URDF: R = Rz(yaw) Ry(pitch) Rx(roll)
  const [cr, sr, cp, sp, cy, sy] = [Math.cos(r), Math.sin(r), Math.cos(p), Math.sin(p), Math.cos(y), Math.sin(y)];
  return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr, 0],
          [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr, 0],
          [-sp, cp * sr, cp * cr, 0], [0, 0, 0, 1]];
}
function axisAngle([x, y, z], a) {  // Rodrigues
  const n = Math.hypot(x, y, z); x /= n; y /= n; z /= n;
  const c = Math.cos(a), s = Math.sin(a), v = 1 - c;
  return [[c + x * x * v, x * y * v - z * s, x * z * v + y * s, 0],
          [y * x * v + z * s, c + y * y * v, y * z * v - x * s, 0],
          [z * x * v - y * s, z * y * v + x * s, c + z * z * v, 0], [0, 0, 0, 1]];
}
const vec = (text, dflt) => (text ? text.trim().split(/\s+/).map(Number) : dflt);
function parseJoints(xml) {
  const joints = [];
  for (const m of xml.matchAll(/<joint\s+name="([^"]+)"\s+type="([^"]+)"\s*>([\s\S]*?)<\/joint>/g)) {
    const body = m[3];
    const origin = body.match(/<origin([^>]*)\/>/)?.[1] ?? "";
    joints.push({
      name: m[1], type: m[2],
      parent: body.match(/<parent\s+link="([^"]+)"/)[1], child: body.match(/<child\s+link="([^"]+)"/)[1],
      xyz: vec(origin.match(/xyz="([^"]+)"/)?.[1], [0, 0, 0]), rpy: vec(origin.match(/rpy="([^"]+)"/)?.[1], [0, 0, 0]),
      axis: vec(body.match(/<axis\s+xyz="([^"]+)"/)?.[1], [1, 0, 0]),
    });
  }
  return joints;
}
/// X_W(link) for every link reached from the root through fixed joints and the arms' joints
/// "<side>_panda_joint1..7" at q[side][0..6].
function forwardKinematics(joints, X_WR, qOf) {
  const X = new Map();
  const children = new Set(joints.map((j) => j.child));
  const roots = [...new Set(joints.map((j) => j.parent))].filter((l) => !children.has(l));
  roots.forEach((r) => X.set(r, X_WR));
  for (let changed = true; changed;) {
    changed = false;
    for (const j of joints) {
      if (!X.has(j.parent) || X.has(j.child)) continue;
      let T = mul(X.get(j.parent), mul(translate(j.xyz), rpy(j.rpy)));
      if (j.type !== "fixed") {
        const m = j.name.match(/^(left|right)_panda_joint([1-7])$/);
        if (!m || !qOf(m[1])) continue;  // a finger joint: the links beyond are not checked
        T = mul(T, axisAngle(j.axis, qOf(m[1])[Number(m[2]) - 1]));
      }
      X.set(j.child, T);
      changed = true;
    }
  }
  return X;
}
function rotationOf(r) {  // quaternion -> matrix
  const { x, y, z, w } = r;
  return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
          [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
          [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]];
}
function poseError(f, T) {
  const dp = Math.hypot(f.translation.x - T[0][3], f.translation.y - T[1][3], f.translation.z - T[2][3]);
  const R = rotationOf(f.rotation);
  // |R_fk - R|_F = 2 sqrt(2) sin(angle / 2): well conditioned for small angles (acos of the
  // trace is not: a trace off by 1e-9 reads as 4e-5 rad).
  let d2 = 0;
  for (let i = 0; i < 3; ++i) for (let k = 0; k < 3; ++k) d2 += (T[i][k] - R[i][k]) ** 2;
  return [dp, 2 * Math.asin(Math.min(1, Math.sqrt(d2) / (2 * Math.SQRT2)))];
}
// Assemblies of fixtures/worlds/bimanual.yaml: the avatar at the origin, the operator station
// 3 m behind it.
const assemblies = [["avatar", translate([0, 0, 0])], ["operator", translate([-3, 0, 0])]];
const instants = moving.filter(({ t }) => qTopics.every((topic) => q.get(topic.split("/").slice(1, 3).join("/"))?.has(t)));
const picks = [instants[0], instants[Math.floor(instants.length / 2)], instants[instants.length - 1]];
let checkedPoses = 0, worstP = 0, worstR = 0;
for (const pick of picks) {
  if (!pick) { fail("no instant with both the scene and the joint states"); break; }
  const poses = new Map(pick.value.transforms.map((f) => [f.child_frame_id, f]));
  for (const [scope, X_WR] of assemblies) {
    const xml = new TextDecoder().decode(attached.get(`${scope}.urdf`)?.data ?? new Uint8Array());
    const X = forwardKinematics(parseJoints(xml), X_WR, (side) => q.get(`${scope}/${side}`)?.get(pick.t));
    let armLinks = 0;
    for (const [link, T] of X) {
      const f = poses.get(`${scope}/${link}`) ?? frames.get(`${scope}/${link}`);
      if (!f) continue;  // a link the world merged away without a frame of its own
      const [dp, dr] = poseError(f, T);
      worstP = Math.max(worstP, dp); worstR = Math.max(worstR, dr);
      if (dp > 1e-6 || dr > 1e-6) fail(`${scope}/${link} at ${pick.t} ns: ${dp} m, ${dr} rad from forward kinematics`);
      checkedPoses += 1;
      if (/panda_link[1-7]$/.test(link)) armLinks += 1;
    }
    if (armLinks !== 14) fail(`${scope}: ${armLinks} arm links checked, expected 14`);
  }
}

// ---- objects at the world file's poses at t = 0 ---------------------------------------------
const start = { table: [0.75, 0, 0.70], cube: [1.05, -0.30, 0.745], can: [1.05, 0.30, 0.78], ball: [1.05, 0.0, 0.755] };
for (const [name, p] of Object.entries(start)) {
  const f = frames.get(name);
  if (!f) { fail(`no frame ${name}`); continue; }
  const [dp, dr] = poseError(f, translate(p));
  if (dp > 1e-9 || dr > 1e-8) fail(`${name} at t = 0: ${dp} m, ${dr} rad from the world file's pose`);
}

// ---- shapes -------------------------------------------------------------------------------------
const bodies = messages.get("/scene/bodies");
const entities = new Map((bodies[0]?.value.entities ?? []).map((e) => [e.id, e]));
for (const e of entities.values()) {
  if (!frames.has(e.frame_id)) fail(`entity ${e.id} on frame ${e.frame_id}, which no transform gives`);
  if (!e.frame_locked) fail(`entity ${e.id} is not frame-locked`);
}
const sizeIs = (s, want) => Math.hypot(s.x - want[0], s.y - want[1], s.z - want[2]) < 1e-9;
if (!entities.get("table")?.cubes.some((c) => sizeIs(c.size, [0.8, 1.2, 0.04]))) fail("table: no 0.8 x 1.2 x 0.04 m cube");
if (!entities.get("ball")?.spheres.some((c) => sizeIs(c.size, [0.07, 0.07, 0.07]))) fail("ball: no sphere of 0.07 m diameter");
if (!entities.get("can")?.cylinders.some((c) => sizeIs(c.size, [0.066, 0.066, 0.12]))) fail("can: no cylinder of 0.066 m diameter, 0.12 m long");
const arms = [...entities.keys()].filter((id) => /^(avatar|operator)\/(left|right)_panda_link[0-7]$/.test(id));
if (arms.length < 28) fail(`${arms.length} arm link entities, expected the 4 arms' links`);

// ---- contacts: the cube's weight on the table -----------------------------------------------------
const contacts = messages.get("/scene/contacts");
if (contacts.length !== moving.length) fail(`${contacts.length} contacts messages, ${moving.length} transform messages`);
let weighed = 0;
for (const { t, value } of contacts) {
  if (t < 1_000_000_000n) continue;  // dropped from 0 (it starts touching the top): settled by 1 s
  const e = value.entities[0];
  if (value.entities.length !== 1 || e.id !== "contacts" || e.frame_id !== "world") { fail(`contacts at ${t}: entities`); break; }
  if (e.spheres.length !== e.arrows.length) fail(`contacts at ${t}: ${e.spheres.length} dots, ${e.arrows.length} arrows`);
  const under = e.spheres.map((s, i) => [s.pose.position, e.arrows[i]])
    .filter(([p]) => Math.abs(p.x - 1.05) < 0.03 && Math.abs(p.y + 0.30) < 0.03 && Math.abs(p.z - 0.72) < 0.01);
  if (under.length === 0) continue;
  for (const [p] of under) if (Math.abs(p.z - 0.72) > 0.002) fail(`cube contact at z = ${p.z} at ${t}`);
  // Arrow length = 5 mm/N * force (SceneRecorder): the shaft and the 12 mm head.
  const force = under.reduce((s, [, a]) => s + (a.shaft_length + a.head_length) / 0.005, 0);
  const weight = 0.2 * 9.81;
  if (Math.abs(force - weight) > 0.01 * weight) fail(`cube's contact forces at ${t} ns add up to ${force} N, its weight is ${weight} N`);
  weighed += 1;
}
if (weighed === 0 && seconds > 1.5) fail("no contacts message shows the cube resting on the table");

await handle.close();
if (failed === 0) {
  console.log(`ok: ${validated} scene messages valid, ${frameNames.length} moving and ${frames.size - frameNames.length} static frames, ` +
              `${entities.size} entities, ${checkedPoses} link poses within ${worstP.toExponential(1)} m and ` +
              `${worstR.toExponential(1)} rad of forward kinematics, the cube weighed in ${weighed} messages`);
}
process.exit(failed === 0 ? 0 : 1);
