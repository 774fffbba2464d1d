// Reads a `hil run --record` file that was cut off (the process killed, or its writes refused)
// with the official streaming reader (@mcap/core's McapStreamReader), independently of the
// C++ side, and checks what a user recovering it gets:
//   - the file starts as MCAP does (magic, header) and has no footer (it was cut off: the
//     indexed reader would refuse it);
//   - the stream reader yields whole records up to the cut and then waits for bytes that never
//     come (not done), without an error: the cut is at or after the end of a complete chunk;
//   - at least MIN_MESSAGES messages, each channel's log times on its own grid from 0, every
//     message JSON {"value": ...} with its schema's number of values;
//   - the 1 kHz channels hold the same number of samples, give or take the one tick a chunk
//     boundary can split.
// The scene's channels (/scene/*, Foxglove's schemas) are read through but not counted.
// Prints "seconds S" (the 1 kHz samples / 1000: the time the recording reached).
// Usage: node check_cut.mjs FILE.mcap MIN_MESSAGES
import { readFile } from "node:fs/promises";
import { McapStreamReader } from "@mcap/core";

const [file, minText] = process.argv.slice(2);
let failed = 0;
const fail = (what) => { failed += 1; console.error(`FAIL: ${what}`); };
const bytes = new Uint8Array(await readFile(file));
const magic = [0x89, 0x4d, 0x43, 0x41, 0x50, 0x30, 0x0d, 0x0a];
if (!magic.every((b, i) => bytes[i] === b)) fail("no MCAP magic at the start");
const tail = bytes.subarray(bytes.length - 8);
if (magic.every((b, i) => tail[i] === b)) fail("the file ends with the magic: it is not cut off");

const reader = new McapStreamReader({ validateCrcs: true });
reader.append(bytes);
const schemas = new Map(), channels = new Map(), counts = new Map(), scene = new Set();
let header = false, messages = 0, chunks = 0;
const rateOf = (topic) => {
  if (/\/(hand|glove)\//.test(topic)) return 100;
  if (/\/ft\//.test(topic)) return 500;
  return 1000;
};
try {
  for (let r; (r = reader.nextRecord()) !== undefined;) {
    if (r.type === "Header") header = true;
    else if (r.type === "Schema") {
      if (r.name.startsWith("foxglove.")) continue;
      const v = JSON.parse(new TextDecoder().decode(r.data)).properties.value;
      schemas.set(r.id, v.type === "array" ? v.minItems : 1);
    } else if (r.type === "Channel") {
      if (r.topic.startsWith("/scene/")) { scene.add(r.id); continue; }
      channels.set(r.id, r);
      counts.set(r.id, 0);
    } else if (r.type === "Message") {
      if (scene.has(r.channelId)) continue;
      const ch = channels.get(r.channelId);
      if (!ch) { fail(`message on unknown channel ${r.channelId}`); break; }
      const n = counts.get(r.channelId);
      const period = 1_000_000_000n / BigInt(rateOf(ch.topic));
      if (r.logTime !== BigInt(n) * period) {
        fail(`${ch.topic} message ${n} at ${r.logTime} ns, expected ${BigInt(n) * period}`);
        break;
      }
      counts.set(r.channelId, n + 1);
      const value = JSON.parse(new TextDecoder().decode(r.data)).value;
      const got = Array.isArray(value) ? value.length : 1;
      if (got !== schemas.get(ch.schemaId)) fail(`${ch.topic}: ${got} values`);
      messages += 1;
    } else if (r.type === "MessageIndex") chunks += 1;
  }
} catch (e) {
  fail(`the stream reader failed before the cut: ${e.message}`);
}
if (!header) fail("no header record");
if (reader.done()) fail("the stream reader says the file is complete");
if (messages < Number(minText)) fail(`${messages} messages, fewer than ${minText}`);
const kHz = [...channels.values()].filter((c) => rateOf(c.topic) === 1000).map((c) => counts.get(c.id));
const lo = Math.min(...kHz), hi = Math.max(...kHz);
if (hi - lo > 1) fail(`1 kHz channels hold ${lo} to ${hi} samples`);
if (failed === 0) {
  console.log(`ok: ${channels.size} channels, ${messages} messages in whole chunks (${chunks} message indexes)`);
  console.log(`seconds ${hi / 1000}`);
}
process.exit(failed === 0 ? 0 : 1);
