// Compares one channel of two `hil run --record` files read with the official reader
// (@mcap/core's McapIndexedReader): every message of LATE at log time t >= LAG + 10 ms against
// EARLY's message at t - LAG, component by component. Passes when each component's largest
// difference is within its tolerance and at least MIN pairs were compared. Prints the largest
// difference per component.
// Usage: node check_lag.mjs EARLY.mcap LATE.mcap TOPIC LAG_S MIN TOL[,TOL...]
import { open } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";

const [early, late, topic, lagText, minText, tolText] = process.argv.slice(2);
const lag = BigInt(Math.round(Number(lagText) * 1e9));
const tolerance = tolText.split(",").map(Number);

async function samples(file) {
  const handle = await open(file, "r");
  const readable = {
    size: async () => BigInt((await handle.stat()).size),
    read: async (offset, length) => {
      const buffer = new Uint8Array(Number(length));
      await handle.read(buffer, 0, Number(length), Number(offset));
      return buffer;
    },
  };
  const reader = await McapIndexedReader.Initialize({ readable });
  const out = new Map();
  const decoder = new TextDecoder();
  for await (const m of reader.readMessages({ topics: [topic] })) {
    out.set(m.logTime, JSON.parse(decoder.decode(m.data)).value);
  }
  await handle.close();
  return out;
}

const a = await samples(early);
const b = await samples(late);
const worst = tolerance.map(() => 0);
let pairs = 0;
let failed = 0;
for (const [t, value] of b) {
  if (t < lag + 10_000_000n) continue;
  const reference = a.get(t - lag);
  if (reference === undefined) continue;
  if (reference.length !== tolerance.length || value.length !== tolerance.length) {
    console.error(`FAIL: ${topic} at ${t} ns has ${value.length} values, expected ${tolerance.length}`);
    process.exit(1);
  }
  pairs += 1;
  value.forEach((v, i) => { worst[i] = Math.max(worst[i], Math.abs(v - reference[i])); });
}
worst.forEach((w, i) => {
  const ok = w <= tolerance[i];
  if (!ok) failed += 1;
  console.log(`${ok ? "ok  " : "FAIL"} ${topic}[${i}]: largest difference ${w.toExponential(2)} <= ${tolerance[i].toExponential(2)}`);
});
if (pairs < Number(minText)) { console.error(`FAIL: only ${pairs} pairs compared`); failed += 1; }
console.log(`${pairs} pairs`);
process.exit(failed ? 1 : 0);
