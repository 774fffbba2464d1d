// Reads the recording written by record_sample_writer with the official MCAP reader
// (@mcap/core) and compares everything with the sequence computed here, independently of the C++
// side (the formulas are the ones documented in record_sample_writer.cpp):
//   - McapIndexedReader on the whole file: header, schemas, channels, statistics (counts and
//     time range), chunk indexes, and every message (topic, sequence, log time, JSON value);
//   - McapStreamReader on the whole file (reaches the footer) and on a copy cut in the middle of
//     the third chunk (every message of the first two chunks, nothing wrong, no exception).
// Usage: node check.mjs FILE.mcap. Exit 0 when every check passed.
import { open, readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";

const file = process.argv[2];
if (!file) {
  console.error("usage: node check.mjs FILE.mcap");
  process.exit(2);
}

let passed = 0;
let failed = 0;
function check(what, ok, detail = "") {
  if (ok) {
    passed += 1;
  } else {
    failed += 1;
    console.error(`FAIL: ${what}${detail ? `: ${detail}` : ""}`);
  }
}
const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

// ------------------------------------------------------------------ the expected recording
const MS = 1_000_000n;
const expected = [];  // in time order, then q, wrench, mode at one instant (the write order)
for (let k = 0; k < 3500; k += 1) {
  const t = BigInt(k) * MS;
  expected.push({ topic: "/avatar/right/arm/q", t, value: [0, 1, 2, 3, 4, 5, 6].map((j) => (7 * k + j) / 64) });
  if (k % 2 === 0) {
    const w = [0, 1, 2, 3, 4, 5].map((j) => -(k + j) / 8);
    if (k % 1000 === 500) w[0] = null;  // NaN in C++, null in JSON
    expected.push({ topic: "/avatar/right/ft/wrench", t, value: w });
  }
  if (k % 10 === 0) expected.push({ topic: "/avatar/right/arm/mode", t, value: Math.floor(k / 10) % 6 });
}
const expectedChannels = {
  "/avatar/right/arm/q": { schema: "hil.Vector7", size: 7, unit: "rad", count: 3500 },
  "/avatar/right/ft/wrench": { schema: "hil.Vector6", size: 6, unit: "N, Nm", count: 1750 },
  "/avatar/right/arm/mode": { schema: "hil.Scalar", size: 1, unit: "enum", count: 350 },
};
const decoder = new TextDecoder();

// Compares a list of decoded messages with a prefix of `expected` (the stream reader yields
// them in file order, which for this file is the write order).
function compareMessages(label, got, want, channelsById) {
  check(`${label}: message count`, got.length === want.length, `${got.length} != ${want.length}`);
  const seq = new Map();
  let bad = 0;
  for (let i = 0; i < Math.min(got.length, want.length); i += 1) {
    const m = got[i];
    const ch = channelsById.get(m.channelId);
    const topic = ch ? ch.topic : `<channel ${m.channelId}>`;
    const next = seq.get(m.channelId) ?? 0;
    seq.set(m.channelId, next + 1);
    let value;
    try {
      value = JSON.parse(decoder.decode(m.data)).value;
    } catch (e) {
      value = `<bad JSON: ${e.message}>`;
    }
    const ok = topic === want[i].topic && m.logTime === want[i].t && m.publishTime === want[i].t &&
      m.sequence === next && same(value, want[i].value);
    if (!ok && bad < 5) {
      console.error(`  ${label} message ${i}: got ${topic} t=${m.logTime} seq=${m.sequence} ` +
        `${JSON.stringify(value)}; want ${want[i].topic} t=${want[i].t} seq=${next} ${JSON.stringify(want[i].value)}`);
    }
    if (!ok) bad += 1;
  }
  check(`${label}: every message matches`, bad === 0, `${bad} differ`);
}

// ------------------------------------------------------------------------- indexed reader
const handle = await open(file, "r");
const size = (await handle.stat()).size;
const readable = {
  size: async () => BigInt(size),
  read: async (offset, length) => {
    const buf = new Uint8Array(Number(length));
    const { bytesRead } = await handle.read(buf, 0, buf.length, Number(offset));
    if (bytesRead !== buf.length) throw new Error(`short read at ${offset}`);
    return buf;
  },
};
const reader = await McapIndexedReader.Initialize({ readable });

check("header profile is empty", reader.header.profile === "", reader.header.profile);
check("header library is 'hil <version>'", /^hil \d+\.\d+\.\d+$/.test(reader.header.library), reader.header.library);

check("three channels", reader.channelsById.size === 3, `${reader.channelsById.size}`);
const seenTopics = new Set();
for (const ch of reader.channelsById.values()) {
  const want = expectedChannels[ch.topic];
  seenTopics.add(ch.topic);
  check(`channel ${ch.topic} expected`, want !== undefined);
  if (!want) continue;
  check(`channel ${ch.topic} message encoding json`, ch.messageEncoding === "json", ch.messageEncoding);
  check(`channel ${ch.topic} unit metadata`, ch.metadata.get("unit") === want.unit, ch.metadata.get("unit"));
  const schema = reader.schemasById.get(ch.schemaId);
  check(`channel ${ch.topic} has its schema`, schema !== undefined);
  if (!schema) continue;
  check(`schema of ${ch.topic} named ${want.schema}`, schema.name === want.schema, schema.name);
  check(`schema of ${ch.topic} is jsonschema`, schema.encoding === "jsonschema", schema.encoding);
  let doc;
  try {
    doc = JSON.parse(decoder.decode(schema.data));
  } catch (e) {
    check(`schema of ${ch.topic} parses as JSON`, false, e.message);
    continue;
  }
  const v = doc?.properties?.value;
  const shapeOk = want.size === 1 ? v?.type === "number"
    : v?.type === "array" && v.minItems === want.size && v.maxItems === want.size && v.items?.type === "number";
  check(`schema of ${ch.topic} describes ${want.size} number(s)`, doc.type === "object" && shapeOk, JSON.stringify(doc));
}
check("every expected topic present", Object.keys(expectedChannels).every((t) => seenTopics.has(t)));
check("two distinct vector schemas and a scalar one", reader.schemasById.size === 3, `${reader.schemasById.size}`);

const stats = reader.statistics;
check("statistics present", stats !== undefined);
if (stats) {
  check("statistics message count", stats.messageCount === BigInt(expected.length), `${stats.messageCount}`);
  check("statistics channel count", stats.channelCount === 3, `${stats.channelCount}`);
  check("statistics schema count", stats.schemaCount === 3, `${stats.schemaCount}`);
  check("statistics start time", stats.messageStartTime === 0n, `${stats.messageStartTime}`);
  check("statistics end time", stats.messageEndTime === 3499n * MS, `${stats.messageEndTime}`);
  check("statistics chunk count", stats.chunkCount === reader.chunkIndexes.length, `${stats.chunkCount}`);
  for (const [id, count] of stats.channelMessageCounts) {
    const topic = reader.channelsById.get(id)?.topic;
    check(`statistics count of ${topic}`, expectedChannels[topic] && count === BigInt(expectedChannels[topic].count), `${count}`);
  }
}
// Chunks of one second of log time: [0, 1) s, [1, 2) s, [2, 3) s, [3, 3.5) s.
check("four chunks", reader.chunkIndexes.length === 4, `${reader.chunkIndexes.length}`);
reader.chunkIndexes.forEach((ci, i) => {
  check(`chunk ${i} time range`, ci.messageStartTime === BigInt(i) * 1000n * MS &&
    ci.messageEndTime === (i === 3 ? 3499n : BigInt(i) * 1000n + 999n) * MS,
    `${ci.messageStartTime}..${ci.messageEndTime}`);
});

const indexed = [];
try {
  for await (const m of reader.readMessages({ validateCrcs: true })) indexed.push(m);
} catch (e) {
  check("indexed reader reads every chunk", false, e.message);
}
compareMessages("indexed reader", indexed, expected, reader.channelsById);

// Topic and time filters go through the message indexes.
const modeOnly = [];
for await (const m of reader.readMessages({ topics: ["/avatar/right/arm/mode"], startTime: 1000n * MS, endTime: 1999n * MS })) {
  modeOnly.push(m);
}
check("indexed reader topic + time filter", modeOnly.length === 100, `${modeOnly.length}`);
await handle.close();

// -------------------------------------------------------------------------- stream reader
function streamRead(bytes) {
  const stream = new McapStreamReader({ validateCrcs: true });
  stream.append(bytes);
  const channels = new Map();
  const messages = [];
  let footer = false;
  let error;
  try {
    for (let rec; (rec = stream.nextRecord()) !== undefined;) {
      if (rec.type === "Channel") channels.set(rec.id, rec);
      if (rec.type === "Message") messages.push(rec);
      if (rec.type === "Footer") footer = true;
    }
  } catch (e) {
    error = e;
  }
  return { channels, messages, footer, error, done: stream.done() };
}

const bytes = new Uint8Array(await readFile(file));
const whole = streamRead(bytes);
check("stream reader: no error on the whole file", whole.error === undefined, `${whole.error}`);
check("stream reader: reaches the footer", whole.footer && whole.done);
compareMessages("stream reader", whole.messages, expected, whole.channels);

// A crash in the middle of the third chunk: the first two chunks must read in full.
const third = reader.chunkIndexes[2];
const cut = Number(third.chunkStartOffset + third.chunkLength / 2n);
const cutResult = streamRead(bytes.subarray(0, cut));
check("stream reader on a cut file: no error", cutResult.error === undefined, `${cutResult.error}`);
check("stream reader on a cut file: not done", !cutResult.done && !cutResult.footer);
const beforeThird = expected.filter((m) => m.t < third.messageStartTime);
compareMessages("stream reader on a cut file", cutResult.messages, beforeThird, cutResult.channels);

console.log(`mcap check (${file.split("/").pop()}): ${passed} passed, ${failed} failed`);
process.exitCode = failed === 0 ? 0 : 1;
