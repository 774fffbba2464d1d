// Reads a `hil run --record` file with the official MCAP reader (@mcap/core) and checks it
// against the signal table, independently of the C++ side:
//   - the indexed reader opens it (summary and footer present: the file is complete);
//   - every channel's topic is "/" + a signal name and its schema has the signal's size;
//   - each signal has rate * duration messages (1 kHz arm, 500 Hz F/T, 100 Hz hands and
//     gloves), with log times on its own grid from 0, strictly increasing;
//   - every message is JSON {"value": ...} with the schema's number of values (or null).
// The scene's channels (/scene/*, Foxglove's schemas) are check_scene.mjs's; they are left out.
// Usage: node check_run.mjs FILE.mcap SIMULATED_SECONDS
import { open } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";

const [file, secondsText] = process.argv.slice(2);
const seconds = Number(secondsText);
let failed = 0;
const fail = (what) => { failed += 1; console.error(`FAIL: ${what}`); };

const handle = await open(file, "r");
const readable = {
  size: async () => BigInt((await handle.stat()).size),
  read: async (offset, length) => {
    const buf = new Uint8Array(Number(length));
    await handle.read(buf, 0, Number(length), Number(offset));
    return buf;
  },
};
let reader;
try {
  reader = await McapIndexedReader.Initialize({ readable });
} catch (e) {
  fail(`indexed reader: ${e.message}`);
  process.exit(1);
}
const rateOf = (topic) => {
  if (/\/(hand|glove)\//.test(topic)) return 100;
  if (/\/ft\//.test(topic)) return 500;
  return 1000;
};
const sizeOfSchema = new Map();
for (const [id, schema] of reader.schemasById) {
  if (schema.name.startsWith("foxglove.")) continue;
  const doc = JSON.parse(new TextDecoder().decode(schema.data));
  const v = doc.properties.value;
  sizeOfSchema.set(id, v.type === "array" ? v.minItems : 1);
}
const channels = [...reader.channelsById.values()].filter((c) => !c.topic.startsWith("/scene/"));
if (channels.length < 50) fail(`only ${channels.length} channels`);
const counts = new Map(), last = new Map();
for (const ch of channels) {
  if (!/^\/(avatar|operator|link)\/[a-z_]+\/[A-Za-z_\/]+$/.test(ch.topic)) fail(`topic ${ch.topic}`);
  counts.set(ch.id, 0);
}
for await (const m of reader.readMessages({ topics: channels.map((c) => c.topic) })) {
  const ch = reader.channelsById.get(m.channelId);
  const n = counts.get(m.channelId);
  const period = 1_000_000_000n / BigInt(rateOf(ch.topic));
  if (m.logTime !== BigInt(n) * period) {
    fail(`${ch.topic} message ${n} at ${m.logTime} ns, expected ${BigInt(n) * period}`);
    process.exit(1);
  }
  counts.set(m.channelId, n + 1);
  const value = JSON.parse(new TextDecoder().decode(m.data)).value;
  const size = sizeOfSchema.get(ch.schemaId);
  const got = Array.isArray(value) ? value.length : 1;
  if (got !== size) fail(`${ch.topic}: ${got} values, schema says ${size}`);
}
for (const ch of channels) {
  // Samples at ticks 0, p, 2p, ... below the last tick: ceil(ticks / p).
  const expected = Math.ceil(seconds * rateOf(ch.topic) - 1e-6);
  if (counts.get(ch.id) !== expected) {
    fail(`${ch.topic}: ${counts.get(ch.id)} messages, expected ${expected}`);
  }
}
await handle.close();
if (failed === 0) console.log(`ok: ${channels.length} channels, ${[...counts.values()].reduce((a, b) => a + b, 0)} messages`);
process.exit(failed === 0 ? 0 : 1);
