// The MCAP writer and the recorder, checked against the MCAP specification by a minimal reader
// written here from the spec (not from the writer): record framing, opcodes in order, the
// footer's offsets, both CRCs (with a bit-by-bit CRC-32, not the writer's table), chunk and
// message index contents, and a file cut short at every byte.
// The official reader (@mcap/core) checks the same files in tests/cli/mcap_reader.sh.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "hil/record/mcap_writer.hpp"
#include "hil/record/recorder.hpp"
#include "hil/record/scene.hpp"

namespace hil::record {
namespace {

using Bytes = std::vector<std::uint8_t>;

// ---------------------------------------------------------------- an independent mini reader

// CRC-32 bit by bit (reflected polynomial 0xEDB88320), the textbook definition.
std::uint32_t bitwiseCrc(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFU;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1U) ^ (0xEDB88320U & (0U - (c & 1U)));
  }
  return ~c;
}

// Little-endian field reader over a byte range; throws when a field runs past the end.
struct Cursor {
  const std::uint8_t* p;
  std::size_t n;
  std::size_t i{0};
  std::uint64_t uint(int bytes) {
    if (i + static_cast<std::size_t>(bytes) > n) throw std::out_of_range("field past end");
    std::uint64_t v = 0;
    for (int k = 0; k < bytes; ++k)
      v |= std::uint64_t{p[i + static_cast<std::size_t>(k)]} << (8 * k);
    i += static_cast<std::size_t>(bytes);
    return v;
  }
  std::uint8_t u8() { return static_cast<std::uint8_t>(uint(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(uint(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(uint(4)); }
  std::uint64_t u64() { return uint(8); }
  std::string str() {
    const std::size_t len = u32();
    if (i + len > n) throw std::out_of_range("string past end");
    std::string s(reinterpret_cast<const char*>(p + i), len);
    i += len;
    return s;
  }
  std::string rest() {
    std::string s(reinterpret_cast<const char*>(p + i), n - i);
    i = n;
    return s;
  }
  bool done() const { return i == n; }
};

struct Record {
  std::uint8_t op;
  std::size_t offset;  // of the opcode, in the file (or in the chunk's records)
  const std::uint8_t* content;
  std::size_t length;
  Cursor cursor() const { return Cursor{content, length}; }
};

// Splits a byte range into records (opcode u8, length u64, content). Stops at the first record
// that does not fit: that is where a streaming reader of a cut file stops too.
std::vector<Record> splitRecords(const std::uint8_t* p, std::size_t n, std::size_t base,
                                 bool* complete = nullptr) {
  std::vector<Record> out;
  std::size_t i = 0;
  while (i < n) {
    if (n - i < 9) break;
    Cursor c{p + i, n - i};
    const std::uint8_t op = c.u8();
    const std::uint64_t len = c.u64();
    if (len > n - i - 9) break;
    out.push_back({op, base + i, p + i + 9, static_cast<std::size_t>(len)});
    i += 9 + static_cast<std::size_t>(len);
  }
  if (complete != nullptr) *complete = i == n;
  return out;
}

const Bytes kMagic{0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

struct Message {
  std::uint16_t channel;
  std::uint32_t sequence;
  std::uint64_t log_time;
  std::uint64_t publish_time;
  std::string data;
  bool operator==(const Message&) const = default;
};

Message parseMessage(const Record& r) {
  Cursor c = r.cursor();
  Message m;
  m.channel = c.u16();
  m.sequence = c.u32();
  m.log_time = c.u64();
  m.publish_time = c.u64();
  m.data = c.rest();
  return m;
}

struct Chunk {
  std::size_t offset;
  std::size_t record_length;  // with the 9-byte prefix
  std::uint64_t start_time, end_time;
  std::vector<Record> records;
  std::vector<Message> messages;
};

// Checks one Chunk record by the spec and returns its contents.
Chunk parseChunk(const Record& r) {
  Cursor c = r.cursor();
  Chunk ch;
  ch.offset = r.offset;
  ch.record_length = 9 + r.length;
  ch.start_time = c.u64();
  ch.end_time = c.u64();
  const std::uint64_t uncompressed_size = c.u64();
  const std::uint32_t crc = c.u32();
  EXPECT_EQ(c.str(), "");  // uncompressed
  const std::uint64_t records_len = c.u64();
  EXPECT_EQ(records_len, uncompressed_size);
  EXPECT_EQ(c.i + records_len, c.n) << "records fill the rest of the chunk";
  const std::uint8_t* records = c.p + c.i;
  EXPECT_EQ(bitwiseCrc(records, records_len), crc);
  bool complete = false;
  ch.records = splitRecords(records, records_len, 0, &complete);
  EXPECT_TRUE(complete);
  for (const Record& rec : ch.records) {
    EXPECT_EQ(rec.op, 0x05) << "only messages in chunks";
    Message m = parseMessage(rec);
    EXPECT_GE(m.log_time, ch.start_time);
    EXPECT_LE(m.log_time, ch.end_time);
    ch.messages.push_back(m);
  }
  return ch;
}

// Everything the mini reader learns from a whole file; checks the framing as it goes.
struct Parsed {
  std::vector<Record> top;
  std::vector<Chunk> chunks;
  std::vector<Message> messages;  // in file order
  std::map<std::uint16_t, std::string> topics;
  std::map<std::uint16_t, std::string> schema_names;
};

Parsed parseFile(const Bytes& f) {
  Parsed out;
  EXPECT_GE(f.size(), 16U);
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), f.begin())) << "leading magic";
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), f.end() - 8)) << "trailing magic";
  bool complete = false;
  out.top = splitRecords(f.data() + 8, f.size() - 16, 8, &complete);
  EXPECT_TRUE(complete) << "records exactly fill the file between the magics";
  for (const Record& r : out.top) {
    if (r.op == 0x06) {
      out.chunks.push_back(parseChunk(r));
      for (const Message& m : out.chunks.back().messages) out.messages.push_back(m);
    }
  }
  return out;
}

std::size_t indexOfOffset(const std::vector<Record>& recs, std::size_t offset) {
  for (std::size_t i = 0; i < recs.size(); ++i) {
    if (recs[i].offset == offset) return i;
  }
  ADD_FAILURE() << "no record at offset " << offset;
  return recs.size();
}

// ------------------------------------------------------------------------- fixtures

McapWriterOptions opts(std::string library, std::size_t chunk_size = 1U << 20U) {
  McapWriterOptions o;
  o.library = std::move(library);
  o.chunk_size = chunk_size;
  return o;
}

// Three channels at different rates over 3.5 s: a 1 kHz vector, a 500 Hz one, a 100 Hz
// scalar. Payload text is made up (the writer does not look at it).
struct Input {
  std::uint16_t channel;
  std::uint64_t t;
  std::string data;
};
std::vector<Input> sampleInputs() {
  std::vector<Input> in;
  for (std::uint64_t ms = 0; ms < 3500; ++ms) {
    const std::uint64_t t = ms * 1'000'000U;
    in.push_back({1, t, "q" + std::to_string(ms)});
    if (ms % 2 == 0) in.push_back({2, t, "w" + std::to_string(ms)});
    if (ms % 10 == 0) in.push_back({3, t, "m" + std::to_string(ms)});
  }
  return in;
}

struct Written {
  Bytes bytes;
  std::vector<Input> inputs;
};

Written writeSample(McapWriterOptions opt = {}) {
  if (opt.library.empty()) opt.library = "hil test";
  auto sink = std::make_unique<MemorySink>();
  MemorySink* s = sink.get();
  Written w;
  {
    McapWriter writer(std::move(sink), opt);
    const auto sa = writer.addSchema("A", "jsonschema", "{\"type\":\"object\"}");
    const auto sb = writer.addSchema("B", "jsonschema", "{}");
    EXPECT_EQ(writer.addChannel(sa, "/a", "json", {{"unit", "rad"}}), 1);
    EXPECT_EQ(writer.addChannel(sb, "/b", "json"), 2);
    EXPECT_EQ(writer.addChannel(0, "/c", "json"), 3);  // schemaless is allowed by the spec
    w.inputs = sampleInputs();
    for (const Input& i : w.inputs) {
      EXPECT_TRUE(writer.write(i.channel, i.t, i.t + 1, i.data)) << writer.error();
    }
    EXPECT_TRUE(writer.close()) << writer.error();
    w.bytes = s->bytes();
  }
  return w;
}

// --------------------------------------------------------------------------------- CRC

TEST(Crc32, PublishedCheckValue) {
  // The check value of CRC-32/ISO-HDLC (the zlib/PNG/MCAP CRC) for "123456789".
  EXPECT_EQ(crc32(std::string_view("123456789")), 0xCBF43926U);
  EXPECT_EQ(crc32(std::string_view("")), 0x00000000U);
  EXPECT_EQ(crc32(std::string_view("The quick brown fox jumps over the lazy dog")), 0x414FA339U);
}

TEST(Crc32, IncrementalEqualsOneShotAndBitwise) {
  Bytes data(1000);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::uint8_t>(i * 131U + 7U);
  Crc32 crc;
  crc.update(data.data(), 1);
  crc.update(data.data() + 1, 499);
  crc.update(data.data() + 500, 500);
  EXPECT_EQ(crc.value(), crc32(data));
  EXPECT_EQ(crc.value(), bitwiseCrc(data.data(), data.size()));
  // Every length 0..64 at every start offset 0..7: the 8-byte steps, the byte tail and any
  // alignment agree with the bit-by-bit definition.
  for (std::size_t start = 0; start < 8; ++start) {
    for (std::size_t len = 0; len <= 64; ++len) {
      ASSERT_EQ(crc32(std::span<const std::uint8_t>(data.data() + start, len)),
                bitwiseCrc(data.data() + start, len))
          << start << " " << len;
    }
  }
}

// ------------------------------------------------------------------------------ layout

TEST(McapWriter, HeaderBytesAreAsTheSpecSays) {
  auto sink = std::make_unique<MemorySink>();
  MemorySink* s = sink.get();
  McapWriter writer(std::move(sink), opts("hil 9.9"));
  // Magic, then Header: opcode 0x01, length 4 + 0 + 4 + 7 = 15, profile "" (u32 0), library.
  const Bytes expected{0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n', 0x01, 15, 0,
                       0,    0,   0,   0,   0,   0,   0,    0,    0,    0,  7,
                       0,    0,   0,   'h', 'i', 'l', ' ',  '9',  '.',  '9'};
  EXPECT_EQ(s->bytes(), expected);
  ASSERT_TRUE(writer.close());
}

TEST(McapWriter, EmptyFileIsCompleteAndIndexed) {
  auto sink = std::make_unique<MemorySink>();
  MemorySink* s = sink.get();
  McapWriter writer(std::move(sink), opts("x"));
  ASSERT_TRUE(writer.close());
  const Parsed p = parseFile(s->bytes());
  std::vector<int> ops;
  for (const Record& r : p.top) ops.push_back(r.op);
  // Header, DataEnd, Statistics (the only non-empty summary group), its SummaryOffset, Footer.
  EXPECT_EQ(ops, (std::vector<int>{0x01, 0x0F, 0x0B, 0x0E, 0x02}));
}

TEST(McapWriter, RecordsAppearInTheSpecifiedOrder) {
  const Written w = writeSample();
  const Parsed p = parseFile(w.bytes);
  std::vector<int> ops;
  for (const Record& r : p.top) {
    if (ops.empty() || ops.back() != r.op) ops.push_back(r.op);  // collapse runs
  }
  // Header; schemas and channels as added; chunk + its message indexes, four times (3.5 s in
  // chunks of 1 s of log time); DataEnd; summary: schemas, channels, statistics, chunk indexes;
  // summary offsets; footer.
  const std::vector<int> expected{0x01, 0x03, 0x04, 0x06, 0x07, 0x06, 0x07, 0x06, 0x07,
                                  0x06, 0x07, 0x0F, 0x03, 0x04, 0x0B, 0x08, 0x0E, 0x02};
  EXPECT_EQ(ops, expected);

  // Header content.
  Cursor h = p.top.front().cursor();
  EXPECT_EQ(h.str(), "");
  EXPECT_EQ(h.str(), "hil test");
  EXPECT_TRUE(h.done());
}

TEST(McapWriter, EveryMessageComesBackWithSequenceNumbers) {
  const Written w = writeSample();
  const Parsed p = parseFile(w.bytes);
  ASSERT_EQ(p.messages.size(), w.inputs.size());
  std::map<std::uint16_t, std::uint32_t> next_seq;
  for (std::size_t i = 0; i < w.inputs.size(); ++i) {
    const Message& m = p.messages[i];
    EXPECT_EQ(m.channel, w.inputs[i].channel);
    EXPECT_EQ(m.log_time, w.inputs[i].t);
    EXPECT_EQ(m.publish_time, w.inputs[i].t + 1);
    EXPECT_EQ(m.data, w.inputs[i].data);
    EXPECT_EQ(m.sequence, next_seq[m.channel]++);
  }
}

TEST(McapWriter, ChunksCloseAfterOneSecondOfLogTime) {
  const Written w = writeSample();
  const Parsed p = parseFile(w.bytes);
  // A message 1 s or more after the open chunk's first one starts a new chunk: [0, 999] ms,
  // [1000, 1999], [2000, 2999], and the rest [3000, 3499] at close(). All three channels have a
  // message at t = 1000 ms; all of them go to the second chunk.
  ASSERT_EQ(p.chunks.size(), 4U);
  const std::uint64_t ms = 1'000'000;
  const std::uint64_t bounds[4][2] = {{0, 999}, {1000, 1999}, {2000, 2999}, {3000, 3499}};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(p.chunks[i].start_time, bounds[i][0] * ms) << i;
    EXPECT_EQ(p.chunks[i].end_time, bounds[i][1] * ms) << i;
  }
}

TEST(McapWriter, ChunksCloseAtTheSizeThreshold) {
  auto sink = std::make_unique<MemorySink>();
  MemorySink* s = sink.get();
  McapWriter writer(std::move(sink), opts("x", 1000));
  const auto ch = writer.addChannel(0, "/x", "json");
  const std::string payload(100, 'p');  // 9 + 22 + 100 = 131 bytes per message record
  for (int i = 0; i < 20; ++i)
    ASSERT_TRUE(writer.write(ch, static_cast<std::uint64_t>(i), 0, payload));
  ASSERT_TRUE(writer.close());
  const Parsed p = parseFile(s->bytes());
  // 8 * 131 = 1048 >= 1000 > 7 * 131: chunks of 8, 8 and the remaining 4.
  ASSERT_EQ(p.chunks.size(), 3U);
  EXPECT_EQ(p.chunks[0].messages.size(), 8U);
  EXPECT_EQ(p.chunks[1].messages.size(), 8U);
  EXPECT_EQ(p.chunks[2].messages.size(), 4U);
}

TEST(McapWriter, MessageIndexesPointAtTheirMessages) {
  const Written w = writeSample();
  const Parsed p = parseFile(w.bytes);
  for (std::size_t i = 0; i < p.top.size(); ++i) {
    if (p.top[i].op != 0x06) continue;
    const Chunk chunk = parseChunk(p.top[i]);
    std::map<std::uint16_t, std::size_t> per_channel;
    for (const Message& m : chunk.messages) ++per_channel[m.channel];
    // The records right after the chunk are its message indexes, one per channel present.
    std::size_t j = i + 1;
    for (; j < p.top.size() && p.top[j].op == 0x07; ++j) {
      Cursor c = p.top[j].cursor();
      const std::uint16_t channel = c.u16();
      const std::uint32_t array_bytes = c.u32();
      ASSERT_EQ(array_bytes % 16U, 0U);
      ASSERT_EQ(c.i + array_bytes, c.n);
      EXPECT_EQ(array_bytes / 16U, per_channel[channel]);
      per_channel.erase(channel);
      for (std::uint32_t k = 0; k < array_bytes / 16U; ++k) {
        const std::uint64_t t = c.u64();
        const std::uint64_t off = c.u64();
        const std::size_t r = indexOfOffset(chunk.records, off);
        ASSERT_LT(r, chunk.records.size());
        EXPECT_EQ(chunk.messages[r].channel, channel);
        EXPECT_EQ(chunk.messages[r].log_time, t);
      }
    }
    EXPECT_TRUE(per_channel.empty()) << "a channel of the chunk has no message index";
  }
}

TEST(McapWriter, FooterSummaryAndCrcsAreConsistent) {
  const Written w = writeSample();
  const Bytes& f = w.bytes;
  const Parsed p = parseFile(f);
  const Record& footer = p.top.back();
  ASSERT_EQ(footer.op, 0x02);
  ASSERT_EQ(footer.length, 20U);
  Cursor c = footer.cursor();
  const std::uint64_t summary_start = c.u64();
  const std::uint64_t summary_offset_start = c.u64();
  const std::uint32_t summary_crc = c.u32();

  // DataEnd is the record right before the summary; its CRC covers every earlier byte.
  const std::size_t s = indexOfOffset(p.top, summary_start);
  ASSERT_LT(s, p.top.size());
  ASSERT_GT(s, 0U);
  const Record& data_end = p.top[s - 1];
  ASSERT_EQ(data_end.op, 0x0F);
  EXPECT_EQ(data_end.cursor().u32(), bitwiseCrc(f.data(), data_end.offset));

  // Summary CRC: from summary_start through the footer's summary_offset_start field.
  const std::size_t crc_end = footer.offset + 9 + 16;
  EXPECT_EQ(summary_crc, bitwiseCrc(f.data() + summary_start, crc_end - summary_start));

  // Summary offsets: each group covers exactly the run of records with its opcode.
  const std::size_t so = indexOfOffset(p.top, summary_offset_start);
  ASSERT_LT(so, p.top.size());
  std::map<int, std::pair<std::size_t, std::size_t>> groups;  // opcode -> (start, end)
  for (std::size_t i = s; i < so; ++i) {
    auto [it, fresh] = groups.try_emplace(p.top[i].op, p.top[i].offset, 0);
    it->second.second = p.top[i].offset + 9 + p.top[i].length;
    (void)fresh;
  }
  std::size_t offsets_seen = 0;
  for (std::size_t i = so; i + 1 < p.top.size(); ++i) {
    ASSERT_EQ(p.top[i].op, 0x0E);
    Cursor g = p.top[i].cursor();
    const int op = g.u8();
    const std::uint64_t start = g.u64();
    const std::uint64_t length = g.u64();
    ASSERT_TRUE(groups.count(op)) << op;
    EXPECT_EQ(start, groups[op].first);
    EXPECT_EQ(start + length, groups[op].second);
    ++offsets_seen;
  }
  EXPECT_EQ(offsets_seen, groups.size());
}

// Attachments (the spec's Attachment 0x09 and AttachmentIndex 0x0A): at top level between the
// header's records and the chunks, CRC over every field before it, indexed in the summary at
// their offsets, counted in the statistics.
TEST(McapWriter, AttachmentsAreTopLevelIndexedAndCounted) {
  auto sink = std::make_unique<MemorySink>();
  MemorySink* mem = sink.get();
  McapWriter w(std::move(sink), opts("test"));
  const std::uint16_t schema = w.addSchema("s", "jsonschema", "{}");
  const std::uint16_t ch = w.addChannel(schema, "/a", "json");
  const std::string urdf = "<robot name=\"r\"/>\n";
  w.addAttachment("r.urdf", "application/xml", urdf, 5, 7);
  w.addAttachment("empty", "", "");
  ASSERT_TRUE(w.write(ch, 10, 10, std::string_view("{}")));
  ASSERT_TRUE(w.close());
  const Parsed p = parseFile(mem->bytes());
  const Bytes& f = mem->bytes();

  std::vector<Record> attachments, indexes;
  std::optional<Record> stats;
  bool chunk_seen = false;
  for (const Record& r : p.top) {
    if (r.op == 0x06) chunk_seen = true;
    if (r.op == 0x09) {
      EXPECT_FALSE(chunk_seen) << "attachments are written before the first chunk";
      attachments.push_back(r);
    }
    if (r.op == 0x0A) indexes.push_back(r);
    if (r.op == 0x0B) stats = r;
  }
  ASSERT_EQ(attachments.size(), 2U);
  ASSERT_EQ(indexes.size(), 2U);
  // log_time, create_time, name, media_type, data (u64 length + bytes), crc of all before it.
  Cursor a = attachments[0].cursor();
  EXPECT_EQ(a.u64(), 5U);
  EXPECT_EQ(a.u64(), 7U);
  EXPECT_EQ(a.str(), "r.urdf");
  EXPECT_EQ(a.str(), "application/xml");
  const std::uint64_t size = a.u64();
  ASSERT_EQ(size, urdf.size());
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(a.p + a.i), size), urdf);
  a.i += size;
  const std::size_t crc_length = a.i;
  EXPECT_EQ(a.u32(), bitwiseCrc(attachments[0].content, crc_length));
  EXPECT_TRUE(a.done());
  // offset, length (whole record), log_time, create_time, data_size, name, media_type.
  for (std::size_t k = 0; k < 2; ++k) {
    Cursor x = indexes[k].cursor();
    EXPECT_EQ(x.u64(), attachments[k].offset);
    EXPECT_EQ(x.u64(), 9 + attachments[k].length);
    EXPECT_EQ(x.u64(), k == 0 ? 5U : 0U);
    EXPECT_EQ(x.u64(), k == 0 ? 7U : 0U);
    EXPECT_EQ(x.u64(), k == 0 ? urdf.size() : 0U);
    EXPECT_EQ(x.str(), k == 0 ? "r.urdf" : "empty");
    EXPECT_EQ(x.str(), k == 0 ? "application/xml" : "");
    EXPECT_TRUE(x.done());
    EXPECT_EQ(f[attachments[k].offset], 0x09);
  }
  // Statistics: message_count u64, schema_count u16, channel_count u32, attachment_count u32.
  ASSERT_TRUE(stats);
  Cursor st = stats->cursor();
  EXPECT_EQ(st.u64(), 1U);
  EXPECT_EQ(st.u16(), 1U);
  EXPECT_EQ(st.u32(), 1U);
  EXPECT_EQ(st.u32(), 2U);
  EXPECT_THROW(w.addAttachment("late", "", ""), std::logic_error);
}

// The scene's FrameTransforms text, written out by hand: 9 significant digits, the time split
// into sec and nsec, every frame under "world"; the real-time path writes the same bytes.
TEST(SceneRecorder, TransformsAreFoxglovesJsonToNineDigits) {
  const double h = std::sqrt(0.5);
  const std::vector<ScenePose> poses{{{0.5, -1.0, 2.25}, {0.0, 0.0, h, h}},
                                     {{1.0 / 3.0, 1e-12, -7.0}, {0.0, 0.0, 0.0, 1.0}}};
  const std::string want =
      R"({"transforms":[{"timestamp":{"sec":1,"nsec":500000000},"parent_frame_id":"world",)"
      R"("child_frame_id":"avatar/right_panda_link4","translation":{"x":0.5,"y":-1,"z":2.25},)"
      R"("rotation":{"x":0,"y":0,"z":0.707106781,"w":0.707106781}},)"
      R"({"timestamp":{"sec":1,"nsec":500000000},"parent_frame_id":"world",)"
      R"("child_frame_id":"collision#7","translation":{"x":0.333333333,"y":1e-12,"z":-7},)"
      R"("rotation":{"x":0,"y":0,"z":0,"w":1}}]})";
  const std::vector<std::string> frames{"avatar/right_panda_link4", "collision#7"};
  EXPECT_EQ(SceneRecorder::formatTransforms(1'500'000'000, frames, poses), want);

  auto sink = std::make_unique<MemorySink>();
  MemorySink* mem = sink.get();
  McapWriter w(std::move(sink), opts("test"));
  SceneRecorder scene(w, frames, 4);
  ASSERT_TRUE(scene.recordTransforms(1'500'000'000, poses)) << scene.error();
  EXPECT_FALSE(scene.recordTransforms(0, std::span(poses).first(1)));  // one pose short
  ASSERT_TRUE(w.close());
  const Parsed p = parseFile(mem->bytes());
  ASSERT_EQ(p.messages.size(), 1U);
  EXPECT_EQ(p.messages[0].data, want);
  EXPECT_EQ(p.messages[0].log_time, 1'500'000'000U);

  McapWriter other(std::make_unique<MemorySink>(), opts("test"));
  EXPECT_THROW(SceneRecorder(other, {"a b"}, 1), std::invalid_argument);
  EXPECT_THROW(SceneRecorder(other, {"q\"uote"}, 1), std::invalid_argument);
}

TEST(McapWriter, SummaryDescribesTheData) {
  const Written w = writeSample();
  const Parsed p = parseFile(w.bytes);
  std::vector<Record> chunk_indexes;
  std::optional<Record> stats;
  std::size_t summary_channels = 0;
  std::size_t summary_schemas = 0;
  bool in_summary = false;
  for (const Record& r : p.top) {
    if (r.op == 0x0F) in_summary = true;
    if (!in_summary) continue;
    if (r.op == 0x08) chunk_indexes.push_back(r);
    if (r.op == 0x0B) stats = r;
    if (r.op == 0x04) {
      Cursor c = r.cursor();
      const std::uint16_t id = c.u16();
      const std::uint16_t schema = c.u16();
      const std::string topic = c.str();
      EXPECT_EQ(c.str(), "json");
      const std::uint32_t map_bytes = c.u32();
      EXPECT_EQ(c.i + map_bytes, c.n);
      const std::map<std::uint16_t, std::pair<std::string, int>> expected{
          {1, {"/a", 1}}, {2, {"/b", 2}}, {3, {"/c", 0}}};
      EXPECT_EQ(topic, expected.at(id).first);
      EXPECT_EQ(schema, expected.at(id).second);
      if (id == 1) {
        EXPECT_EQ(c.str(), "unit");
        EXPECT_EQ(c.str(), "rad");
      }
      ++summary_channels;
    }
    if (r.op == 0x03) ++summary_schemas;
  }
  EXPECT_EQ(summary_channels, 3U);
  EXPECT_EQ(summary_schemas, 2U);

  ASSERT_TRUE(stats.has_value());
  Cursor c = stats->cursor();
  EXPECT_EQ(c.u64(), w.inputs.size());  // message_count
  EXPECT_EQ(c.u16(), 2);                // schema_count
  EXPECT_EQ(c.u32(), 3U);               // channel_count
  EXPECT_EQ(c.u32(), 0U);               // attachments
  EXPECT_EQ(c.u32(), 0U);               // metadata
  EXPECT_EQ(c.u32(), 4U);               // chunks
  EXPECT_EQ(c.u64(), 0U);               // first log time
  EXPECT_EQ(c.u64(), 3'499'000'000U);   // last log time
  const std::uint32_t map_bytes = c.u32();
  EXPECT_EQ(map_bytes, 3U * 10U);
  EXPECT_EQ(c.u16(), 1);
  EXPECT_EQ(c.u64(), 3500U);
  EXPECT_EQ(c.u16(), 2);
  EXPECT_EQ(c.u64(), 1750U);
  EXPECT_EQ(c.u16(), 3);
  EXPECT_EQ(c.u64(), 350U);
  EXPECT_TRUE(c.done());

  ASSERT_EQ(chunk_indexes.size(), p.chunks.size());
  for (std::size_t i = 0; i < chunk_indexes.size(); ++i) {
    Cursor ci = chunk_indexes[i].cursor();
    EXPECT_EQ(ci.u64(), p.chunks[i].start_time);
    EXPECT_EQ(ci.u64(), p.chunks[i].end_time);
    EXPECT_EQ(ci.u64(), p.chunks[i].offset);         // chunk_start_offset
    EXPECT_EQ(ci.u64(), p.chunks[i].record_length);  // chunk_length, prefix included
    const std::uint32_t offsets_bytes = ci.u32();
    ASSERT_EQ(offsets_bytes % 10U, 0U);
    std::size_t index_bytes = 0;
    for (std::uint32_t k = 0; k < offsets_bytes / 10U; ++k) {
      const std::uint16_t channel = ci.u16();
      const std::size_t r = indexOfOffset(p.top, ci.u64());
      ASSERT_LT(r, p.top.size());
      EXPECT_EQ(p.top[r].op, 0x07);
      EXPECT_EQ(p.top[r].cursor().u16(), channel);
      index_bytes += 9 + p.top[r].length;
    }
    EXPECT_EQ(ci.u64(), index_bytes);  // message_index_length
    EXPECT_EQ(ci.str(), "");
    const std::uint64_t compressed = ci.u64();
    const std::uint64_t uncompressed = ci.u64();
    EXPECT_EQ(compressed, uncompressed);
    EXPECT_TRUE(ci.done());
  }
}

TEST(McapWriter, SameInputGivesIdenticalBytes) {
  EXPECT_EQ(writeSample().bytes, writeSample().bytes);
}

TEST(McapWriter, FileCutAnywhereKeepsEveryCompleteChunk) {
  McapWriterOptions opt;
  opt.chunk_duration_ns = 100'000'000;  // many small chunks in a short file
  const Written w = writeSample(opt);
  const Parsed full = parseFile(w.bytes);
  ASSERT_GT(full.chunks.size(), 30U);
  // Every cut point up to just past the second chunk (inside the header, schemas, channels,
  // chunk prefixes, records and message indexes), then a stride over the rest.
  const std::size_t dense = full.chunks[1].offset + full.chunks[1].record_length + 300;
  for (std::size_t cut = 0; cut < w.bytes.size(); cut += cut < dense ? 1 : 997) {
    std::size_t expected = 0;
    for (const Chunk& c : full.chunks) {
      if (c.offset + c.record_length <= cut) expected += c.messages.size();
    }
    // What a streaming reader does: magic, then records until one does not fit.
    std::size_t got = 0;
    if (cut >= 8) {
      ASSERT_TRUE(std::equal(kMagic.begin(), kMagic.end(), w.bytes.begin()));
      const auto recs = splitRecords(w.bytes.data() + 8, cut - 8, 8);
      for (const Record& r : recs) {
        if (r.op == 0x06) got += parseChunk(r).messages.size();
      }
    }
    ASSERT_EQ(got, expected) << "cut at " << cut;
  }
}

// ----------------------------------------------------------------------------- bad input

TEST(McapWriter, BadCallsAreRefusedWithAReason) {
  auto sink = std::make_unique<MemorySink>();
  EXPECT_THROW(McapWriter(nullptr, {}), std::invalid_argument);
  EXPECT_THROW(McapWriter(std::make_unique<MemorySink>(), opts("x", 0)), std::invalid_argument);
  McapWriter writer(std::move(sink), opts("x"));
  EXPECT_THROW((void)writer.addSchema("", "jsonschema", "{}"), std::invalid_argument);
  EXPECT_THROW((void)writer.addChannel(7, "/t", "json"), std::invalid_argument);
  EXPECT_THROW((void)writer.addChannel(0, "", "json"), std::invalid_argument);
  const auto ch = writer.addChannel(0, "/t", "json");
  EXPECT_THROW((void)writer.addChannel(0, "/t", "json"), std::invalid_argument);

  EXPECT_FALSE(writer.write(42, 0, 0, std::string_view("x")));
  EXPECT_NE(writer.error().find("unknown channel 42"), std::string::npos) << writer.error();
  // The failure is sticky, and close() still finishes a readable file.
  EXPECT_FALSE(writer.write(ch, 0, 0, std::string_view("x")));
  EXPECT_FALSE(writer.close());
  EXPECT_TRUE(writer.closed());
  EXPECT_FALSE(writer.close()) << "idempotent";
  EXPECT_THROW((void)writer.addChannel(0, "/u", "json"), std::logic_error);
}

TEST(McapWriter, WriteAfterCloseIsRefused) {
  auto sink = std::make_unique<MemorySink>();
  MemorySink* s = sink.get();
  McapWriter writer(std::move(sink), opts("x"));
  const auto ch = writer.addChannel(0, "/t", "json");
  ASSERT_TRUE(writer.write(ch, 5, 5, std::string_view("{}")));
  ASSERT_TRUE(writer.close());
  ASSERT_TRUE(writer.close());
  const std::size_t size = s->bytes().size();
  EXPECT_FALSE(writer.write(ch, 6, 6, std::string_view("{}")));
  EXPECT_EQ(s->bytes().size(), size) << "nothing after the closing magic";
  EXPECT_EQ(parseFile(s->bytes()).messages.size(), 1U);
}

TEST(FileSink, UnwritablePathIsNamed) {
  try {
    FileSink sink("/nonexistent-dir-for-hil-test/out.mcap");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir-for-hil-test/out.mcap"),
              std::string::npos)
        << e.what();
  }
}

TEST(FileSink, FileOnDiskEqualsMemoryBytes) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("hil_record_mcap_test_" + std::to_string(::getpid()) + ".mcap");
  // `mem` (when given) is read before the writer, and with it the sink, is destroyed.
  auto write = [](std::unique_ptr<ByteSink> sink, const MemorySink* mem, Bytes* out) {
    McapWriter w(std::move(sink), opts("x", 4096));
    const auto ch = w.addChannel(0, "/t", "json");
    for (std::uint64_t i = 0; i < 5000; ++i) {
      EXPECT_TRUE(w.write(ch, i * 1000, i * 1000, std::string_view("{\"value\":1}")));
    }
    EXPECT_TRUE(w.close()) << w.error();
    if (mem != nullptr) *out = mem->bytes();
  };
  write(std::make_unique<FileSink>(path.string()), nullptr, nullptr);
  auto mem = std::make_unique<MemorySink>();
  const MemorySink* m = mem.get();
  Bytes memory;
  write(std::move(mem), m, &memory);
  std::ifstream in(path, std::ios::binary);
  const Bytes disk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(disk.size(), memory.size());
  EXPECT_TRUE(disk == memory);
  std::filesystem::remove(path);
}

// ----------------------------------------------------------- stop by signal, or by a crash

volatile sig_atomic_t g_stop = 0;
extern "C" void onStop(int /*signal*/) { g_stop = 1; }

// Child process: records 1 kHz samples into `path` until SIGINT, then closes (the runtime's
// pattern: the handler sets a flag, the loop sees it and calls close()). Without SA_RESTART, a
// signal during write(2) surfaces as EINTR, which FileSink must retry. Exit 0 when close()
// succeeded, 3 otherwise.
[[noreturn]] void recordUntilStopped(const std::string& path) {
  struct sigaction sa {};
  sa.sa_handler = onStop;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  int rc = 3;
  try {
    McapWriterOptions o = opts("x", 4096);
    auto w = McapWriter::toFile(path, o);
    const auto ch = w->addChannel(0, "/t", "json");
    std::uint64_t t = 0;
    const std::string payload = "{\"value\":[1,2,3,4,5,6,7]}";
    while (g_stop == 0) {
      if (!w->write(ch, t, t, payload)) break;
      t += 1'000'000;
      if (t % 100'000'000 == 0) ::usleep(1000);  // let the parent's signal land mid-run
    }
    rc = w->close() ? 0 : 3;
  } catch (...) {}
  ::_exit(rc);
}

Bytes readAll(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(McapWriter, SigintThenCloseLeavesACompleteFile) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("hil_record_sigint_" + std::to_string(::getpid()) + ".mcap");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) recordUntilStopped(path.string());
  ::usleep(200'000);
  ASSERT_EQ(::kill(child, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "close() after SIGINT failed";
  const Bytes f = readAll(path);
  const Parsed p = parseFile(f);  // both magics, every record whole, chunk CRCs
  ASSERT_FALSE(p.top.empty());
  EXPECT_EQ(p.top.back().op, 0x02) << "ends with the footer";
  EXPECT_GT(p.messages.size(), 100U);
  for (std::size_t i = 0; i < p.messages.size(); ++i) {
    ASSERT_EQ(p.messages[i].sequence, i) << "no message lost or doubled by EINTR";
  }
  std::filesystem::remove(path);
}

TEST(McapWriter, SigkillLeavesEveryWrittenChunkReadable) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("hil_record_sigkill_" + std::to_string(::getpid()) + ".mcap");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) recordUntilStopped(path.string());
  ::usleep(200'000);
  ASSERT_EQ(::kill(child, SIGKILL), 0);  // no close(): a crash
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  const Bytes f = readAll(path);
  ASSERT_GE(f.size(), 8U);
  ASSERT_TRUE(std::equal(kMagic.begin(), kMagic.end(), f.begin()));
  // What a streaming reader sees: complete records from the start; every chunk among them
  // passes its CRC (parseChunk) and its messages are numbered from 0 without a gap.
  const auto recs = splitRecords(f.data() + 8, f.size() - 8, 8);
  std::size_t chunks = 0;
  std::uint32_t next = 0;
  for (const Record& r : recs) {
    if (r.op != 0x06) continue;
    ++chunks;
    for (const Message& m : parseChunk(r).messages) ASSERT_EQ(m.sequence, next++);
  }
  EXPECT_GT(chunks, 1U) << "chunks reach the file while the process runs";
  std::filesystem::remove(path);
}

// ------------------------------------------------------------------------------- recorder

TEST(Recorder, SamplesAreShortestRoundTripJson) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Recorder::formatSample(std::vector<double>{1.5, -0.0, nan, 1e300, 0.1, -inf, 3}),
            R"({"value":[1.5,-0,null,1e+300,0.1,null,3]})");
  EXPECT_EQ(Recorder::formatSample(std::vector<double>{2.0}), R"({"value":2})");
  EXPECT_EQ(Recorder::formatSample(std::vector<double>{-2.2250738585072014e-308, 5e-324}),
            R"({"value":[-2.2250738585072014e-308,5e-324]})");
}

TEST(Recorder, ChannelPerSignalWithJsonAndJsonSchema) {
  auto sink = std::make_unique<MemorySink>();
  MemorySink* s = sink.get();
  auto rec = Recorder::toSink(std::move(sink));
  const auto q = rec->addSignal("avatar/right/arm/q", 7, "rad", "joint positions");
  const auto mode = rec->addSignal("avatar/right/arm/mode", 1, "enum");
  const auto dq = rec->addSignal("avatar/right/arm/dq", 7, "rad/s");
  const std::vector<double> v7{0, 1, 2, 3, 4, 5, 6.5};
  ASSERT_TRUE(rec->record(q, 1'000'000, v7));
  ASSERT_TRUE(rec->record(mode, 1'000'000, 2.0));
  ASSERT_TRUE(rec->record(dq, 2'000'000, v7));
  ASSERT_TRUE(rec->close());

  const Parsed p = parseFile(s->bytes());
  ASSERT_EQ(p.messages.size(), 3U);
  EXPECT_EQ(p.messages[0].data, R"({"value":[0,1,2,3,4,5,6.5]})");
  EXPECT_EQ(p.messages[1].data, R"({"value":2})");
  EXPECT_EQ(p.messages[0].log_time, 1'000'000U);
  EXPECT_EQ(p.messages[2].log_time, 2'000'000U);

  // Two schemas (7-vector and scalar), shared; three channels named "/" + signal.
  std::vector<std::string> schemas;
  std::vector<std::string> topics;
  for (const Record& r : p.top) {
    if (r.op == 0x0F) break;
    Cursor c = r.cursor();
    if (r.op == 0x03) {
      (void)c.u16();
      schemas.push_back(c.str());
      EXPECT_EQ(c.str(), "jsonschema");
    }
    if (r.op == 0x04) {
      (void)c.u16();
      (void)c.u16();
      topics.push_back(c.str());
      EXPECT_EQ(c.str(), "json");
    }
  }
  EXPECT_EQ(schemas, (std::vector<std::string>{"hil.Vector7", "hil.Scalar"}));
  EXPECT_EQ(topics, (std::vector<std::string>{"/avatar/right/arm/q", "/avatar/right/arm/mode",
                                              "/avatar/right/arm/dq"}));
  // Library "hil" or "hil <version>".
  Cursor h = p.top.front().cursor();
  (void)h.str();
  EXPECT_EQ(h.str().rfind("hil", 0), 0U);
}

TEST(Recorder, BadSignalsAndSamplesAreRejected) {
  auto rec = Recorder::toSink(std::make_unique<MemorySink>());
  EXPECT_THROW((void)rec->addSignal("", 1), std::invalid_argument);
  EXPECT_THROW((void)rec->addSignal("a b", 1), std::invalid_argument);
  EXPECT_THROW((void)rec->addSignal("a\"b", 1), std::invalid_argument);
  EXPECT_THROW((void)rec->addSignal("/a", 1), std::invalid_argument);
  EXPECT_THROW((void)rec->addSignal("a//b", 1), std::invalid_argument);
  EXPECT_THROW((void)rec->addSignal("a/b", 0), std::invalid_argument);
  const auto h = rec->addSignal("a/b", 3);
  EXPECT_THROW((void)rec->addSignal("a/b", 3), std::invalid_argument);
  const std::vector<double> two{1, 2};
  EXPECT_FALSE(rec->record(h, 0, two));
  EXPECT_NE(rec->error().find("wrong size"), std::string::npos);
  EXPECT_FALSE(rec->record(h, -1, std::vector<double>{1, 2, 3}));
  EXPECT_FALSE(rec->record(SignalHandle{9}, 0, 1.0));
  // A rejected sample does not stop the recording.
  EXPECT_TRUE(rec->record(h, 0, std::vector<double>{1, 2, 3}));
  EXPECT_TRUE(rec->close());
}

TEST(Recorder, AddsAScenariosSignalTable) {
  auto sink = std::make_unique<MemorySink>();
  MemorySink* s = sink.get();
  auto rec = Recorder::toSink(std::move(sink));
  std::vector<scenario::SignalInfo> table(2);
  table[0].name = "avatar/left/hand/current";
  table[0].size = 5;
  table[0].unit = "A";
  table[1].name = "link/up/latency";
  table[1].size = 1;
  table[1].unit = "s";
  const auto handles = rec->addSignals(table);
  ASSERT_EQ(handles.size(), 2U);
  EXPECT_TRUE(rec->record(handles[0], 0, std::vector<double>{1, 2, 3, 4, 5}));
  EXPECT_TRUE(rec->record(handles[1], 0, 0.002));
  ASSERT_TRUE(rec->close());
  const Parsed p = parseFile(s->bytes());
  ASSERT_EQ(p.messages.size(), 2U);
  EXPECT_EQ(p.messages[1].data, R"({"value":0.002})");
}

TEST(Recorder, SchemaNamesItsShape) {
  EXPECT_EQ(Recorder::schemaFor(1).find("\"title\":\"hil.Scalar\"") != std::string::npos, true);
  const std::string v6 = Recorder::schemaFor(6);
  EXPECT_NE(v6.find("\"minItems\":6"), std::string::npos);
  EXPECT_NE(v6.find("\"maxItems\":6"), std::string::npos);
}

}  // namespace
}  // namespace hil::record
