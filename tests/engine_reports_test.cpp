// The JUnit, JSON and summary writers (hil/report/junit, json_report, summary; hil/util/text).
// Expected documents are written out by hand below; nasty strings are checked by parsing the
// output back with a small XML parser and a small JSON parser written here from the specs
// (XML 1.0 section 2-4, RFC 8259), independent of the writers' code, and with xmllint and
// node when they are installed.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "hil/engine/result.hpp"
#include "hil/report/json_report.hpp"
#include "hil/report/junit.hpp"
#include "hil/report/summary.hpp"
#include "hil/util/text.hpp"

namespace fs = std::filesystem;
using hil::engine::CriterionResult;
using hil::engine::Figure;
using hil::engine::ScenarioResult;

namespace {

// ---- test-local UTF-8 and XML -------------------------------------------------------------

void appendUtf8(std::string& out, unsigned long cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

// Code points of a UTF-8 text; throws on malformed input (RFC 3629 table 3-7).
std::vector<unsigned long> codePoints(const std::string& s) {
  std::vector<unsigned long> cps;
  for (std::size_t i = 0; i < s.size();) {
    const auto b = static_cast<unsigned char>(s[i]);
    int n = b < 0x80 ? 1 : (b >> 5) == 6 ? 2 : (b >> 4) == 14 ? 3 : (b >> 3) == 30 ? 4 : 0;
    if (n == 0 || i + static_cast<std::size_t>(n) > s.size())
      throw std::runtime_error("bad UTF-8 at " + std::to_string(i));
    unsigned long cp = n == 1 ? b : n == 2 ? (b & 0x1Fu) : n == 3 ? (b & 0x0Fu) : (b & 0x07u);
    for (int k = 1; k < n; ++k) {
      const auto c = static_cast<unsigned char>(s[i + static_cast<std::size_t>(k)]);
      if ((c & 0xC0) != 0x80)
        throw std::runtime_error("bad UTF-8 continuation at " + std::to_string(i));
      cp = (cp << 6) | (c & 0x3Fu);
    }
    const unsigned long min[] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < min[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
      throw std::runtime_error("bad UTF-8 value at " + std::to_string(i));
    cps.push_back(cp);
    i += static_cast<std::size_t>(n);
  }
  return cps;
}

struct XmlElement {
  std::string name;
  std::vector<std::pair<std::string, std::string>> attributes;
  std::vector<XmlElement> children;
  std::string text;  // all character data directly inside, references resolved

  const std::string& attr(const std::string& key) const {
    for (const auto& [k, v] : attributes) {
      if (k == key) return v;
    }
    throw std::runtime_error("<" + name + "> has no attribute " + key);
  }
  bool has(const std::string& key) const {
    for (const auto& kv : attributes) {
      if (kv.first == key) return true;
    }
    return false;
  }
  std::vector<const XmlElement*> all(const std::string& child) const {
    std::vector<const XmlElement*> v;
    for (const auto& c : children) {
      if (c.name == child) v.push_back(&c);
    }
    return v;
  }
};

// Enough of XML 1.0 for what a JUnit writer may produce: the declaration, elements,
// attributes, character data and the five entities plus character references; comments,
// CDATA, DTDs and processing instructions are rejected (we never write them). Every
// well-formedness rule that applies to that subset is checked.
class XmlParser {
 public:
  explicit XmlParser(std::string doc) : s_(std::move(doc)) {}

  XmlElement parse() {
    for (unsigned long cp : codePoints(s_)) {  // every character must be an XML Char
      const bool ok = cp == 0x9 || cp == 0xA || cp == 0xD || (cp >= 0x20 && cp <= 0xD7FF) ||
                      (cp >= 0xE000 && cp <= 0xFFFD) || (cp >= 0x10000 && cp <= 0x10FFFF);
      if (!ok)
        throw std::runtime_error("character U+" + std::to_string(cp) + " is not allowed in XML");
    }
    const std::string decl = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>";
    if (s_.compare(0, decl.size(), decl) != 0) fail("no XML declaration");
    i_ = decl.size();
    space();
    XmlElement root = element();
    space();
    if (i_ != s_.size()) fail("content after the root element");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("XML: " + what + " at byte " + std::to_string(i_));
  }
  bool at(char c) const { return i_ < s_.size() && s_[i_] == c; }
  void expect(char c) {
    if (!at(c)) fail(std::string("expected '") + c + "'");
    ++i_;
  }
  void space() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\t' || s_[i_] == '\r'))
      ++i_;
  }
  std::string name() {
    const std::size_t start = i_;
    const auto first = [](char c) {
      return std::isalpha(static_cast<unsigned char>(c)) || c == '_' || c == ':';
    };
    const auto rest = [&](char c) {
      return first(c) || std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '.';
    };
    if (i_ >= s_.size() || !first(s_[i_])) fail("expected a name");
    while (i_ < s_.size() && rest(s_[i_])) ++i_;
    return s_.substr(start, i_ - start);
  }
  void reference(std::string& out) {
    expect('&');
    const std::size_t semi = s_.find(';', i_);
    if (semi == std::string::npos || semi - i_ > 10) fail("unterminated reference");
    const std::string ref = s_.substr(i_, semi - i_);
    i_ = semi + 1;
    static const std::map<std::string, char> kEntities = {
        {"lt", '<'}, {"gt", '>'}, {"amp", '&'}, {"quot", '"'}, {"apos", '\''}};
    if (auto it = kEntities.find(ref); it != kEntities.end()) {
      out += it->second;
      return;
    }
    if (ref.size() < 2 || ref[0] != '#') fail("unknown entity &" + ref + ";");
    const bool hex = ref[1] == 'x';
    const std::string digits = ref.substr(hex ? 2 : 1);
    if (digits.empty() || digits.find_first_not_of(hex ? "0123456789abcdefABCDEF" : "0123456789") !=
                              std::string::npos)
      fail("bad character reference");
    const unsigned long cp = std::stoul(digits, nullptr, hex ? 16 : 10);
    const bool ok = cp == 0x9 || cp == 0xA || cp == 0xD || (cp >= 0x20 && cp <= 0xD7FF) ||
                    (cp >= 0xE000 && cp <= 0xFFFD) || (cp >= 0x10000 && cp <= 0x10FFFF);
    if (!ok) fail("character reference to a non-Char");
    appendUtf8(out, cp);
  }
  XmlElement element() {
    expect('<');
    XmlElement e;
    e.name = name();
    for (;;) {
      const std::size_t before = i_;
      space();
      if (at('/') || at('>')) break;
      if (i_ == before) fail("attributes must be separated by white space");
      std::string key = name();
      space();
      expect('=');
      space();
      expect('"');
      std::string value;
      while (!at('"')) {
        if (i_ >= s_.size()) fail("unterminated attribute value");
        const char c = s_[i_];
        if (c == '<') fail("'<' in an attribute value");
        if (c == '&') {
          reference(value);
        } else {
          // Attribute-value normalisation (XML 1.0 section 3.3.3): literal white space
          // characters become spaces, which is why a writer must use references for them.
          value += (c == '\t' || c == '\n' || c == '\r') ? ' ' : c;
          ++i_;
        }
      }
      ++i_;
      if (e.has(key)) fail("duplicate attribute " + key);
      e.attributes.emplace_back(std::move(key), std::move(value));
    }
    if (at('/')) {
      ++i_;
      expect('>');
      return e;
    }
    expect('>');
    for (;;) {
      if (i_ >= s_.size()) fail("unterminated element <" + e.name + ">");
      if (s_.compare(i_, 2, "</") == 0) {
        i_ += 2;
        if (name() != e.name) fail("mismatched end tag for <" + e.name + ">");
        space();
        expect('>');
        return e;
      }
      if (s_.compare(i_, 2, "<!") == 0 || s_.compare(i_, 2, "<?") == 0) fail("unexpected markup");
      if (at('<')) {
        e.children.push_back(element());
      } else if (at('&')) {
        reference(e.text);
      } else {
        if (s_.compare(i_, 3, "]]>") == 0) fail("']]>' in character data");
        // Line-end normalisation (section 2.11): a literal CR reads back as LF.
        if (s_[i_] == '\r') {
          e.text += '\n';
          if (i_ + 1 < s_.size() && s_[i_ + 1] == '\n') ++i_;
        } else {
          e.text += s_[i_];
        }
        ++i_;
      }
    }
  }

  std::string s_;
  std::size_t i_{0};
};

// ---- test-local JSON (RFC 8259) -----------------------------------------------------------

struct Json {
  enum class Kind { null, boolean, number, string, array, object } kind{Kind::null};
  bool b{false};
  double n{0};
  std::string s;
  std::vector<Json> a;
  // An object's members in order: keys[i] names values[i] (two vectors, because a pair holding
  // the type being defined is not a complete type yet).
  std::vector<std::string> keys;
  std::vector<Json> values;

  const Json& operator[](const std::string& key) const {
    if (kind != Kind::object) throw std::runtime_error("not an object, looking for " + key);
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] == key) return values[i];
    }
    throw std::runtime_error("no key " + key);
  }
  const Json& operator[](std::size_t i) const { return a.at(i); }
  bool isNull() const { return kind == Kind::null; }
};

class JsonParser {
 public:
  explicit JsonParser(std::string doc) : s_(std::move(doc)) {}
  Json parse() {
    codePoints(s_);  // RFC 8259 section 8.1: UTF-8
    Json v = value();
    ws();
    if (i_ != s_.size()) fail("trailing text");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("JSON: " + what + " at byte " + std::to_string(i_));
  }
  void ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\t' || s_[i_] == '\r'))
      ++i_;
  }
  bool literal(const char* word) {
    const std::string w(word);
    if (s_.compare(i_, w.size(), w) != 0) return false;
    i_ += w.size();
    return true;
  }
  unsigned hex4() {
    if (i_ + 4 > s_.size()) fail("short \\u escape");
    unsigned v = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = s_[i_++];
      v <<= 4;
      if (c >= '0' && c <= '9')
        v |= static_cast<unsigned>(c - '0');
      else if (c >= 'a' && c <= 'f')
        v |= static_cast<unsigned>(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F')
        v |= static_cast<unsigned>(c - 'A' + 10);
      else
        fail("bad hex digit");
    }
    return v;
  }
  std::string string() {
    if (s_[i_] != '"') fail("expected a string");
    ++i_;
    std::string out;
    for (;;) {
      if (i_ >= s_.size()) fail("unterminated string");
      const auto c = static_cast<unsigned char>(s_[i_++]);
      if (c == '"') return out;
      if (c < 0x20) fail("raw control character in a string");
      if (c != '\\') {
        out += static_cast<char>(c);
        continue;
      }
      if (i_ >= s_.size()) fail("unterminated escape");
      const char e = s_[i_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          unsigned long cp = hex4();
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            if (!literal("\\u")) fail("lone high surrogate");
            const unsigned lo = hex4();
            if (lo < 0xDC00 || lo > 0xDFFF) fail("bad low surrogate");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
            fail("lone low surrogate");
          }
          appendUtf8(out, cp);
          break;
        }
        default: fail(std::string("bad escape \\") + e);
      }
    }
  }
  Json value() {
    ws();
    if (i_ >= s_.size()) fail("expected a value");
    Json v;
    const char c = s_[i_];
    if (c == '{') {
      v.kind = Json::Kind::object;
      ++i_;
      ws();
      if (s_[i_] == '}') {
        ++i_;
        return v;
      }
      for (;;) {
        ws();
        std::string key = string();
        ws();
        if (s_[i_++] != ':') fail("expected ':'");
        v.keys.push_back(std::move(key));
        v.values.push_back(value());
        ws();
        if (s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (s_[i_] == '}') {
          ++i_;
          return v;
        }
        fail("expected ',' or '}'");
      }
    }
    if (c == '[') {
      v.kind = Json::Kind::array;
      ++i_;
      ws();
      if (s_[i_] == ']') {
        ++i_;
        return v;
      }
      for (;;) {
        v.a.push_back(value());
        ws();
        if (s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (s_[i_] == ']') {
          ++i_;
          return v;
        }
        fail("expected ',' or ']'");
      }
    }
    if (c == '"') {
      v.kind = Json::Kind::string;
      v.s = string();
      return v;
    }
    if (literal("true")) {
      v.kind = Json::Kind::boolean;
      v.b = true;
      return v;
    }
    if (literal("false")) {
      v.kind = Json::Kind::boolean;
      return v;
    }
    if (literal("null")) return v;
    // number = [ minus ] int [ frac ] [ exp ], int without leading zeros
    const std::size_t start = i_;
    if (s_[i_] == '-') ++i_;
    if (i_ < s_.size() && s_[i_] == '0') {
      ++i_;
    } else if (i_ < s_.size() && s_[i_] >= '1' && s_[i_] <= '9') {
      while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
    } else {
      fail("expected a value");
    }
    if (i_ < s_.size() && s_[i_] == '.') {
      ++i_;
      if (i_ >= s_.size() || !std::isdigit(static_cast<unsigned char>(s_[i_])))
        fail("digits after '.'");
      while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
    }
    if (i_ < s_.size() && (s_[i_] == 'e' || s_[i_] == 'E')) {
      ++i_;
      if (i_ < s_.size() && (s_[i_] == '+' || s_[i_] == '-')) ++i_;
      if (i_ >= s_.size() || !std::isdigit(static_cast<unsigned char>(s_[i_])))
        fail("digits in the exponent");
      while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
    }
    v.kind = Json::Kind::number;
    v.s = s_.substr(start, i_ - start);  // the text, to check digits exactly
    v.n = std::strtod(v.s.c_str(), nullptr);
    return v;
  }

  std::string s_;
  std::size_t i_{0};
};

// ---- fixtures -----------------------------------------------------------------------------

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "hil-reports-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

bool haveTool(const char* name) {
  return std::system((std::string("command -v ") + name + " >/dev/null 2>&1").c_str()) == 0;
}

// One passing scenario and one failing, broken-off one, with values chosen so every line of
// the expected documents below can be worked out by hand.
std::vector<ScenarioResult> sampleResults() {
  ScenarioResult a;
  a.name = "push-reflex";
  a.file = "scenarios/safety/push-reflex.yaml";
  a.seed = 7;
  a.completed = true;
  a.duration_s = 20.0;
  a.simulated_s = 20.0;
  a.wall_s = 1.25;
  CriterionResult stops;
  stops.id = "stops";
  stops.type = "reflex";
  stops.passed = true;
  stops.expected = "reflex within 0.020 s";
  stops.actual = "0.004 s";
  stops.t = 5.004;
  stops.figures = {{"latency", 0.004, "s"}};
  stops.line = 12;
  stops.column = 5;
  a.criteria = {stops};
  a.figures = {{"real_time_factor", 16.0, ""}};

  ScenarioResult b;
  b.name = "link-outage";
  b.file = "scenarios/safety/link-outage.yaml";
  b.seed = 3;
  b.completed = false;
  b.error = "killed by signal 11 (SIGSEGV)";
  b.duration_s = 10.0;
  b.simulated_s = 2.5;
  b.wall_s = 0.5;
  CriterionResult hold;
  hold.id = "hold";
  hold.type = "holds_pose";
  hold.description = "palm stays put";
  hold.passed = false;
  hold.expected = "drift <= 0.005 m";
  hold.actual = "0.012 m";
  hold.t = 2.25;
  hold.figures = {{"max_drift", 0.012, "m"}};
  hold.line = 20;
  hold.column = 5;
  b.criteria = {hold};
  return {a, b};
}

}  // namespace

// ---- helpers ------------------------------------------------------------------------------

TEST(ReportUtil, ShortestNumberRoundTripsAndIgnoresLocale) {
  using hil::util::shortestNumber;
  EXPECT_EQ(shortestNumber(0.1), "0.1");
  EXPECT_EQ(shortestNumber(20.0), "20");
  EXPECT_EQ(shortestNumber(-0.0), "-0");
  EXPECT_EQ(shortestNumber(1e21), "1e+21");
  EXPECT_EQ(shortestNumber(1.0 / 3.0), "0.3333333333333333");   // 16 digits suffice here
  EXPECT_EQ(shortestNumber(0.1 + 0.2), "0.30000000000000004");  // 17 are needed here
  EXPECT_EQ(shortestNumber(5e-324), "5e-324");
  EXPECT_EQ(shortestNumber(std::numeric_limits<double>::max()), "1.7976931348623157e+308");
  EXPECT_EQ(shortestNumber(std::nan("")), "nan");
  EXPECT_EQ(shortestNumber(-HUGE_VAL), "-inf");
  EXPECT_EQ(hil::util::fixedNumber(2.0 / 3.0, 3), "0.667");
  EXPECT_EQ(hil::util::fixedNumber(1e300, 1).size(), 303u);  // 301 digits, '.', one decimal
}

TEST(ReportUtil, DecodeUtf8RejectsEveryIllFormedKind) {
  std::size_t n = 0;
  EXPECT_EQ(hil::util::decodeUtf8("\xC3\xA9", 0, n), 0xE9);  // é
  EXPECT_EQ(n, 2u);
  EXPECT_EQ(hil::util::decodeUtf8("\xF0\x9F\x98\x80", 0, n), 0x1F600);
  EXPECT_EQ(n, 4u);
  for (const char* bad : {"\x80", "\xC0\xAF", "\xE0\x80\xAF", "\xED\xA0\x80", "\xF4\x90\x80\x80",
                          "\xF5\x80\x80\x80", "\xC3", "\xE2\x82", "\xFF"}) {
    EXPECT_EQ(hil::util::decodeUtf8(bad, 0, n), -1) << "for bytes of " << std::strlen(bad);
    EXPECT_EQ(n, 1u);
  }
}

TEST(ReportUtil, AtomicWriteReplacesTheFileAsAWhole) {
  TempDir dir;
  const fs::path file = dir.path / "new" / "folder" / "junit.xml";
  hil::util::writeFileAtomically(file, "old contents\n");  // creates the folders
  EXPECT_EQ(readFile(file), "old contents\n");

  // A reader that opened the old file keeps reading the old file in full: the new one is a
  // different file renamed over the name, never the old one truncated and rewritten.
  const int reader = ::open(file.c_str(), O_RDONLY);
  ASSERT_GE(reader, 0);
  hil::util::writeFileAtomically(file, "new\n");
  char buf[64] = {};
  const ssize_t n = ::read(reader, buf, sizeof buf);
  ::close(reader);
  EXPECT_EQ(std::string(buf, static_cast<std::size_t>(std::max<ssize_t>(n, 0))), "old contents\n");
  EXPECT_EQ(readFile(file), "new\n");

  std::size_t entries = 0;  // no temporary file left behind
  for (const auto& e : fs::directory_iterator(file.parent_path())) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1u);

  struct stat st {};
  ASSERT_EQ(::stat(file.c_str(), &st), 0);
  const mode_t mask = ::umask(0);
  ::umask(mask);
  EXPECT_EQ(st.st_mode & 0777, 0666 & ~mask);  // the user's usual permissions, not mkstemp's 0600
}

TEST(ReportUtil, AtomicWriteFailureNamesThePathAndLeavesNothing) {
  TempDir dir;
  fs::create_directory(dir.path / "taken");  // a folder where the file should go
  try {
    hil::util::writeFileAtomically(dir.path / "taken", "x");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot write " + (dir.path / "taken").string() + ": Is a directory");
  }
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir.path)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1u);  // only the folder itself: the temporary file was removed

  std::ofstream(dir.path / "file") << "x";
  EXPECT_THROW(hil::util::writeFileAtomically(dir.path / "file" / "below.xml", "x"),
               std::runtime_error);
}

// ---- XML escaping ---------------------------------------------------------------------------

TEST(JunitEscape, EntitiesReferencesAndBytesXmlCannotCarry) {
  using hil::report::xmlEscape;
  EXPECT_EQ(xmlEscape("a<b>&\"c'd"), "a&lt;b&gt;&amp;&quot;c&apos;d");
  EXPECT_EQ(xmlEscape("tab\tlf\ncr\r"), "tab&#9;lf&#10;cr&#13;");
  EXPECT_EQ(xmlEscape("tab\tlf\ncr\r<'", hil::report::XmlContext::text),
            "tab\tlf\ncr&#13;&lt;&apos;");
  EXPECT_EQ(xmlEscape(std::string("nul\0.", 5)), "nul\\x00.");
  EXPECT_EQ(xmlEscape("\x01\x1b[31m\x1f"), "\\x01\\x1b[31m\\x1f");
  EXPECT_EQ(xmlEscape("]]>"), "]]&gt;");
  EXPECT_EQ(xmlEscape("Kraft \xC3\xBC"
                      "berschritten \xE2\x80\x94 \xE5\x8A\x9B \xF0\x9F\xA4\x96"),
            "Kraft \xC3\xBC"
            "berschritten \xE2\x80\x94 \xE5\x8A\x9B \xF0\x9F\xA4\x96");  // kept
  EXPECT_EQ(xmlEscape("\xFF\xC3("), "\\xff\\xc3(");           // invalid UTF-8, byte by byte
  EXPECT_EQ(xmlEscape("\xED\xA0\x80"), "\\xed\\xa0\\x80");    // an encoded surrogate
  EXPECT_EQ(xmlEscape("\xEF\xBF\xBE!"), "\\xef\\xbf\\xbe!");  // U+FFFE is no XML Char
  EXPECT_EQ(xmlEscape("\xEF\xBF\xBF"), "\\xef\\xbf\\xbf");    // nor is U+FFFF
  EXPECT_EQ(xmlEscape("\xE5\x8A"), "\\xe5\\x8a");             // a truncated sequence
  EXPECT_EQ(xmlEscape("\x7F"), "\x7F");                       // DEL is a Char in XML 1.0
}

// ---- JUnit ----------------------------------------------------------------------------------

TEST(Junit, DocumentForTwoScenarios) {
  const std::string expected =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<testsuites name=\"hil\" tests=\"4\" failures=\"1\" errors=\"1\" time=\"1.750\">\n"
      "  <testsuite name=\"push-reflex\" tests=\"2\" failures=\"0\" errors=\"0\" skipped=\"0\" "
      "time=\"1.250\">\n"
      "    <properties>\n"
      "      <property name=\"file\" value=\"scenarios/safety/push-reflex.yaml\"/>\n"
      "      <property name=\"seed\" value=\"7\"/>\n"
      "      <property name=\"duration_s\" value=\"20\"/>\n"
      "      <property name=\"simulated_s\" value=\"20\"/>\n"
      "      <property name=\"completed\" value=\"true\"/>\n"
      "      <property name=\"figure.real_time_factor\" value=\"16\"/>\n"
      "    </properties>\n"
      "    <testcase classname=\"push-reflex\" name=\"stops\" time=\"0\">\n"
      "      <system-out>expected reflex within 0.020 s, actual 0.004 s, at t = 5.004 s\n"
      "latency = 0.004 s\n"
      "</system-out>\n"
      "    </testcase>\n"
      "    <testcase classname=\"push-reflex\" name=\"completed\" time=\"1.250\"/>\n"
      "  </testsuite>\n"
      "  <testsuite name=\"link-outage\" tests=\"2\" failures=\"1\" errors=\"1\" skipped=\"0\" "
      "time=\"0.500\">\n"
      "    <properties>\n"
      "      <property name=\"file\" value=\"scenarios/safety/link-outage.yaml\"/>\n"
      "      <property name=\"seed\" value=\"3\"/>\n"
      "      <property name=\"duration_s\" value=\"10\"/>\n"
      "      <property name=\"simulated_s\" value=\"2.5\"/>\n"
      "      <property name=\"completed\" value=\"false\"/>\n"
      "    </properties>\n"
      "    <testcase classname=\"link-outage\" name=\"hold\" time=\"0\">\n"
      "      <failure message=\"expected drift &lt;= 0.005 m, actual 0.012 m, at t = 2.250 s\" "
      "type=\"holds_pose\">"
      "scenarios/safety/link-outage.yaml:20:5: holds_pose criterion &apos;hold&apos; failed\n"
      "palm stays put\n"
      "expected drift &lt;= 0.005 m, actual 0.012 m, at t = 2.250 s\n"
      "max_drift = 0.012 m\n"
      "</failure>\n"
      "      <system-out>expected drift &lt;= 0.005 m, actual 0.012 m, at t = 2.250 s\n"
      "max_drift = 0.012 m\n"
      "</system-out>\n"
      "    </testcase>\n"
      "    <testcase classname=\"link-outage\" name=\"completed\" time=\"0.500\">\n"
      "      <error message=\"killed by signal 11 (SIGSEGV)\" type=\"incomplete\">"
      "the run broke off at t = 2.500 s of 10.000 s: killed by signal 11 (SIGSEGV)\n"
      "</error>\n"
      "    </testcase>\n"
      "  </testsuite>\n"
      "</testsuites>\n";
  EXPECT_EQ(hil::report::junitXml(sampleResults()), expected);
}

TEST(Junit, NegativeControlKeepsEachVerdictAndAddsExpect) {
  // A control that needs `reached` to fail: it failed, `calm` passed. Written out by hand.
  ScenarioResult r;
  r.name = "limit-off";
  r.file = "ci/limit-off.yaml";
  r.completed = true;
  r.negative_control = true;
  r.wall_s = 0.5;
  CriterionResult reached;
  reached.id = "reached";
  reached.type = "no_reflex";
  reached.passed = false;
  reached.expect_fail = true;
  reached.expected = "no reflex";
  reached.actual = "reflex";
  reached.line = 9;
  reached.column = 5;
  CriterionResult calm = reached;
  calm.id = "calm";
  calm.passed = true;
  calm.expect_fail = false;
  calm.actual = "no reflex";
  r.criteria = {reached, calm};
  EXPECT_TRUE(r.passed());
  const std::string doc = hil::report::junitXml({r});
  EXPECT_NO_THROW(XmlParser(doc).parse());
  EXPECT_NE(doc.find("<testsuite name=\"limit-off\" tests=\"4\" failures=\"1\" errors=\"0\""),
            std::string::npos)
      << doc;
  EXPECT_NE(doc.find("<property name=\"expect.fail\" value=\"reached\"/>"), std::string::npos);
  EXPECT_NE(doc.find("<failure message=\"expected no reflex, actual reflex\" type=\"no_reflex\">"),
            std::string::npos);
  EXPECT_NE(doc.find("<testcase classname=\"limit-off\" name=\"expect\" time=\"0\">\n"
                     "      <system-out>expected to fail: reached; exactly these failed\n"),
            std::string::npos)
      << doc;

  // Now `reached` passes too: the control failed, and says so in its expect case.
  r.criteria[0].passed = true;
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(r.expectationMismatch(),
            "expected to fail: reached; passed, expected to fail: reached");
  const std::string bad = hil::report::junitXml({r});
  EXPECT_NE(bad.find("tests=\"4\" failures=\"1\""), std::string::npos) << bad;
  EXPECT_NE(bad.find("<failure message=\"expected to fail: reached; passed, expected to fail: "
                     "reached\" type=\"expect\">"),
            std::string::npos)
      << bad;
  // And another criterion failing as well is a mismatch of its own.
  r.criteria[0].passed = false;
  r.criteria[1].passed = false;
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(r.expectationMismatch(), "expected to fail: reached; failed, not expected to: calm");
}

TEST(Junit, AFailedRecordingIsACaseOfItsOwn) {
  // Every criterion passed, but the recording stopped at 1.5 s (a full disk): the scenario
  // fails, by one extra `recording` case whose failure says why; JSON and summary say so too.
  ScenarioResult r;
  r.name = "rec";
  r.file = "ci/rec.yaml";
  r.completed = true;
  r.recording = "out/rec.mcap";
  r.recording_error = "the recording stopped at t = 1.500 s: write to 'out/rec.mcap' failed";
  CriterionResult ok;
  ok.id = "calm";
  ok.type = "no_reflex";
  ok.passed = true;
  r.criteria = {ok};
  EXPECT_FALSE(r.passed());
  const std::string doc = hil::report::junitXml({r});
  EXPECT_NO_THROW(XmlParser(doc).parse());
  // Cases: calm, recording, completed.
  EXPECT_NE(doc.find("<testsuite name=\"rec\" tests=\"3\" failures=\"1\" errors=\"0\""),
            std::string::npos)
      << doc;
  EXPECT_NE(doc.find("<testcase classname=\"rec\" name=\"recording\" time=\"0\">\n"
                     "      <failure message=\"the recording stopped at t = 1.500 s: write to "
                     "&apos;out/rec.mcap&apos; failed\" type=\"recording\">"),
            std::string::npos)
      << doc;
  EXPECT_NE(hil::report::jsonReport({r}).find(
                "\"recording_error\": \"the recording stopped at t = 1.500 s"),
            std::string::npos);
  r.recording_error.clear();
  EXPECT_TRUE(r.passed());
  EXPECT_EQ(hil::report::junitXml({r}).find("<testcase classname=\"rec\" name=\"recording\""),
            std::string::npos);
}

TEST(Junit, NoScenariosIsStillAValidDocument) {
  const std::string doc = hil::report::junitXml({});
  EXPECT_EQ(doc,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
            "<testsuites name=\"hil\" tests=\"0\" failures=\"0\" errors=\"0\" time=\"0.000\">\n"
            "</testsuites>\n");
  EXPECT_NO_THROW(XmlParser(doc).parse());
}

TEST(Junit, NastyStringsParseBackToWhatWasWritten) {
  // Every text field gets markup characters, white space that attribute normalisation would
  // eat, control characters, non-ASCII text and invalid UTF-8.
  const std::string markup = "a<b>&c\"d'e ]]> &amp;";
  const std::string spaced = "line 1\nline 2\ttab\r\nCRLF";
  const std::string controls = std::string("nul\0 esc\x1b bell\x07", 15);
  const std::string unicode =
      "Kraft \xC3\xBC"
      "berschritten \xE2\x80\x94 \xE5\x8A\x9B \xF0\x9F\xA4\x96";
  const std::string broken = "bad \xFF\xFE utf8 \xC3";

  ScenarioResult r;
  r.name = markup + unicode;
  r.file = "scenarios/" + unicode + "/" + markup + ".yaml";
  r.seed = 18446744073709551615ull;  // the largest seed, written exactly
  r.completed = false;
  r.error = spaced + controls + broken;
  r.duration_s = 1.0;
  r.simulated_s = std::nan("");
  r.wall_s = -1.0;  // a broken clock must not make the document invalid
  r.recording = "out/" + unicode + ".mcap";
  r.figures = {{"rtf " + markup, std::nan(""), controls}, {"inf", HUGE_VAL, "x"}};
  CriterionResult c;
  c.id = controls + unicode;
  c.type = markup;
  c.description = spaced;
  c.passed = false;
  c.expected = "< 0.020 m & \"tight\"";
  c.actual = broken;
  c.t = 1.5;
  c.figures = {{spaced, 0.1, unicode}};
  r.criteria = {c};

  const std::string doc = hil::report::junitXml({r});
  XmlElement root;
  ASSERT_NO_THROW(root = XmlParser(doc).parse()) << doc;

  // What each field must read back as: the text itself where XML can carry it; control
  // characters and invalid bytes as \xNN (worked out by hand from the strings above).
  const std::string controls_back = "nul\\x00 esc\\x1b bell\\x07";
  const std::string broken_back = "bad \\xff\\xfe utf8 \\xc3";

  ASSERT_EQ(root.name, "testsuites");
  EXPECT_EQ(root.attr("tests"), "2");
  EXPECT_EQ(root.attr("failures"), "1");
  EXPECT_EQ(root.attr("errors"), "1");
  EXPECT_EQ(root.attr("time"), "0.000");
  const auto suites = root.all("testsuite");
  ASSERT_EQ(suites.size(), 1u);
  const XmlElement& suite = *suites[0];
  EXPECT_EQ(suite.attr("name"), markup + unicode);
  EXPECT_EQ(suite.attr("time"), "0.000");

  std::map<std::string, std::string> props;
  for (const XmlElement* p : suite.all("properties").at(0)->all("property"))
    props[p->attr("name")] = p->attr("value");
  EXPECT_EQ(props["file"], r.file);
  EXPECT_EQ(props["seed"], "18446744073709551615");
  EXPECT_EQ(props["simulated_s"], "nan");
  EXPECT_EQ(props["recording"], r.recording);
  EXPECT_EQ(props["figure.rtf " + markup], "nan " + controls_back);
  EXPECT_EQ(props["figure.inf"], "inf x");

  const auto cases = suite.all("testcase");
  ASSERT_EQ(cases.size(), 2u);
  EXPECT_EQ(cases[0]->attr("classname"), markup + unicode);
  EXPECT_EQ(cases[0]->attr("name"), controls_back + unicode);
  const XmlElement& failure = *cases[0]->all("failure").at(0);
  EXPECT_EQ(failure.attr("message"),
            "expected < 0.020 m & \"tight\", actual " + broken_back + ", at t = 1.500 s");
  EXPECT_EQ(failure.attr("type"), markup);
  // Character data keeps line feeds and tabs; the CR of "\r\n" was written as &#13;, so it
  // survives line-end normalisation.
  EXPECT_NE(failure.text.find("\n" + spaced + "\n"), std::string::npos) << failure.text;
  EXPECT_NE(failure.text.find("0.1 " + unicode), std::string::npos);

  EXPECT_EQ(cases[1]->attr("name"), "completed");
  const XmlElement& error = *cases[1]->all("error").at(0);
  EXPECT_EQ(error.attr("message"), spaced + controls_back + broken_back);
  EXPECT_EQ(error.text, "the run broke off at t = nan s of 1.000 s: " + spaced + controls_back +
                            broken_back + "\n");
}

TEST(Junit, OurParserRejectsWhatXmlForbids) {
  // The parser above must be able to fail, or the test before proves nothing.
  const std::string head = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>";
  for (const std::string body :
       {"<a b=\"<\"/>", "<a>&bogus;</a>", "<a>x & y</a>", "<a></b>", "<a>\x01</a>", "<a>\xFF</a>",
        "<a>]]></a>", "<a b=\"1\" b=\"2\"/>", "<a>&#1;</a>", "<a/><b/>", "<a b=\"x\"c=\"y\"/>"}) {
    EXPECT_THROW(XmlParser(head + body).parse(), std::runtime_error) << body;
  }
}

TEST(Junit, WrittenFileIsWellFormedForXmllint) {
  if (!haveTool("xmllint")) GTEST_SKIP() << "xmllint is not installed (Debian: libxml2-utils)";
  TempDir dir;
  auto results = sampleResults();
  results[1].error = "nasty <&\"'> \x01\x1b \xFF \xC3\xA9 \xE5\x8A\x9B\r\n";
  results[1].criteria[0].id = "]]> & \x7f";
  const fs::path file = dir.path / "results.xml";
  hil::report::writeJunit(file, results);
  EXPECT_EQ(std::system(("xmllint --noout '" + file.string() + "'").c_str()), 0);
  // Our layout's schema (also used by tests/cli/junit_schema.sh on `hil run` output).
  const std::string xsd = std::string(HIL_SOURCE_DIR) + "/tests/cli/junit_schema.xsd";
  EXPECT_EQ(
      std::system(
          ("xmllint --noout --schema '" + xsd + "' '" + file.string() + "' 2>/dev/null").c_str()),
      0);
  const fs::path empty = dir.path / "empty.xml";
  hil::report::writeJunit(empty, {});
  EXPECT_EQ(
      std::system(
          ("xmllint --noout --schema '" + xsd + "' '" + empty.string() + "' 2>/dev/null").c_str()),
      0);
  // And xmllint does reject a broken file, so the check above can fail.
  std::ofstream(dir.path / "bad.xml") << "<?xml version=\"1.0\"?><a>\x01</a>";
  EXPECT_NE(std::system(
                ("xmllint --noout '" + (dir.path / "bad.xml").string() + "' 2>/dev/null").c_str()),
            0);
}

// ---- JSON -----------------------------------------------------------------------------------

TEST(JsonReport, StringEscaping) {
  using hil::report::jsonString;
  EXPECT_EQ(jsonString(""), "\"\"");
  EXPECT_EQ(jsonString("a\"b\\c/d"), "\"a\\\"b\\\\c/d\"");
  EXPECT_EQ(jsonString("\n\t\r\b\f"), "\"\\n\\t\\r\\b\\f\"");
  EXPECT_EQ(jsonString(std::string("\0\x01\x1f\x7f", 4)), "\"\\u0000\\u0001\\u001f\x7f\"");
  EXPECT_EQ(jsonString("<\xC3\xA9 \xE5\x8A\x9B \xF0\x9F\xA4\x96>"),
            "\"<\xC3\xA9 \xE5\x8A\x9B \xF0\x9F\xA4\x96>\"");
  EXPECT_EQ(jsonString("x\xE2\x80\xA8y\xE2\x80\xA9"), "\"x\\u2028y\\u2029\"");
  EXPECT_EQ(jsonString("bad \xFF\xC3"), "\"bad \\\\xff\\\\xc3\"");
}

TEST(JsonReport, Numbers) {
  using hil::report::jsonNumber;
  EXPECT_EQ(jsonNumber(0.1), "0.1");
  EXPECT_EQ(jsonNumber(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(jsonNumber(-0.0), "-0");
  EXPECT_EQ(jsonNumber(1e21), "1e+21");
  EXPECT_EQ(jsonNumber(std::nan("")), "null");
  EXPECT_EQ(jsonNumber(HUGE_VAL), "null");
  EXPECT_EQ(jsonNumber(-HUGE_VAL), "null");
}

TEST(JsonReport, DocumentWithoutScenarios) {
  EXPECT_EQ(hil::report::jsonReport({}),
            "{\n"
            "  \"format\": \"hil-run\",\n"
            "  \"version\": 1,\n"
            "  \"passed\": true,\n"
            "  \"totals\": {\"scenarios\": 0, \"passed\": 0, \"failed\": 0, \"incomplete\": 0, "
            "\"criteria\": 0, \"criteria_passed\": 0, \"criteria_failed\": 0, \"simulated_s\": 0, "
            "\"wall_s\": 0},\n"
            "  \"scenarios\": []\n"
            "}\n");
}

TEST(JsonReport, DocumentForOneScenario) {
  auto results = sampleResults();
  results.resize(1);
  EXPECT_EQ(
      hil::report::jsonReport(results),
      "{\n"
      "  \"format\": \"hil-run\",\n"
      "  \"version\": 1,\n"
      "  \"passed\": true,\n"
      "  \"totals\": {\"scenarios\": 1, \"passed\": 1, \"failed\": 0, \"incomplete\": 0, "
      "\"criteria\": 1, \"criteria_passed\": 1, \"criteria_failed\": 0, \"simulated_s\": 20, "
      "\"wall_s\": 1.25},\n"
      "  \"scenarios\": [\n"
      "    {\n"
      "      \"name\": \"push-reflex\",\n"
      "      \"file\": \"scenarios/safety/push-reflex.yaml\",\n"
      "      \"seed\": 7,\n"
      "      \"passed\": true,\n"
      "      \"completed\": true,\n"
      "      \"negative_control\": false,\n"
      "      \"error\": \"\",\n"
      "      \"duration_s\": 20,\n"
      "      \"simulated_s\": 20,\n"
      "      \"wall_s\": 1.25,\n"
      "      \"recording\": \"\",\n"
      "      \"recording_error\": \"\",\n"
      "      \"figures\": [\n"
      "        {\"name\": \"real_time_factor\", \"value\": 16, \"unit\": \"\"}\n"
      "      ],\n"
      "      \"criteria\": [\n"
      "      {\n"
      "        \"id\": \"stops\",\n"
      "        \"type\": \"reflex\",\n"
      "        \"description\": \"\",\n"
      "        \"passed\": true,\n"
      "        \"expect_fail\": false,\n"
      "        \"expected\": \"reflex within 0.020 s\",\n"
      "        \"actual\": \"0.004 s\",\n"
      "        \"t\": 5.004,\n"
      "        \"message\": \"expected reflex within 0.020 s, actual 0.004 s, at t = 5.004 s\",\n"
      "        \"line\": 12,\n"
      "        \"column\": 5,\n"
      "        \"figures\": [\n"
      "          {\"name\": \"latency\", \"value\": 0.004, \"unit\": \"s\"}\n"
      "        ]\n"
      "      }\n"
      "      ]\n"
      "    }\n"
      "  ]\n"
      "}\n");
}

namespace {

ScenarioResult nastyJsonScenario() {
  ScenarioResult r;
  r.name = "q\"uote\\back/slash\n\t\x01 \xC3\xA9 \xE5\x8A\x9B";
  r.file = "bad \xFF utf8.yaml";
  r.seed = 18446744073709551615ull;
  r.completed = false;
  r.error = "";
  r.duration_s = 0.1 + 0.2;
  r.simulated_s = std::nan("");
  r.wall_s = HUGE_VAL;
  r.figures = {{"rtf", -0.0, ""}, {"tiny", 5e-324, "s"}};
  CriterionResult c;
  c.id = "";
  c.type = "signal";
  c.passed = false;
  c.expected = "<= 1";
  c.actual = "nan";
  c.t = std::nullopt;
  c.line = 3;
  c.column = 7;
  r.criteria = {c};
  return r;
}

}  // namespace

TEST(JsonReport, NastyValuesParseBack) {
  const std::string doc = hil::report::jsonReport({nastyJsonScenario()});
  Json root;
  ASSERT_NO_THROW(root = JsonParser(doc).parse()) << doc;
  EXPECT_FALSE(root["passed"].b);
  EXPECT_EQ(root["totals"]["incomplete"].n, 1.0);
  EXPECT_TRUE(root["totals"]["simulated_s"].isNull());  // NaN + nothing is NaN: null
  const Json& s = root["scenarios"][0];
  EXPECT_EQ(s["name"].s, "q\"uote\\back/slash\n\t\x01 \xC3\xA9 \xE5\x8A\x9B");
  EXPECT_EQ(s["file"].s, "bad \\xff utf8.yaml");
  EXPECT_EQ(s["seed"].s, "18446744073709551615");  // the digits exactly
  EXPECT_EQ(s["completed"].kind, Json::Kind::boolean);
  EXPECT_FALSE(s["completed"].b);
  EXPECT_EQ(s["error"].s, "");
  EXPECT_EQ(s["duration_s"].n, 0.1 + 0.2);  // bit for bit
  EXPECT_TRUE(s["simulated_s"].isNull());
  EXPECT_TRUE(s["wall_s"].isNull());
  EXPECT_EQ(s["figures"][0]["value"].s, "-0");
  EXPECT_EQ(s["figures"][1]["value"].n, 5e-324);
  const Json& c = s["criteria"][0];
  EXPECT_EQ(c["id"].s, "");
  EXPECT_TRUE(c["t"].isNull());
  EXPECT_EQ(c["message"].s, "expected <= 1, actual nan");
  EXPECT_EQ(c["line"].n, 3.0);
  EXPECT_EQ(c["figures"].kind, Json::Kind::array);
  EXPECT_TRUE(c["figures"].a.empty());
}

TEST(JsonReport, OurParserRejectsWhatJsonForbids) {
  for (const std::string bad : {"{\"a\": NaN}", "[1,]", "\"\x01\"", "01", "1.", "{\"a\" 1}",
                                "\"\\x41\"", "\"\\ud800\"", "[\xFF]", "{} x"}) {
    EXPECT_THROW(JsonParser(bad).parse(), std::runtime_error) << bad;
  }
}

TEST(JsonReport, WrittenFileParsesInNode) {
  if (!haveTool("node")) GTEST_SKIP() << "node is not installed";
  TempDir dir;
  const fs::path file = dir.path / "results.json";
  hil::report::writeJsonReport(file, {nastyJsonScenario()});
  // JavaScript's own parser; it prints back a few values to compare with what we wrote.
  const fs::path out = dir.path / "node.txt";
  const std::string script =
      "const r = JSON.parse(require('fs').readFileSync(process.argv[1], 'utf8'));"
      "const s = r.scenarios[0];"
      "process.stdout.write(JSON.stringify([s.name, s.duration_s, s.simulated_s, "
      "s.criteria[0].t, Object.is(s.figures[0].value, -0), s.figures[1].value]));";
  const std::string cmd =
      "node -e \"" + script + "\" '" + file.string() + "' > '" + out.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_EQ(readFile(out),
            "[\"q\\\"uote\\\\back/slash\\n\\t\\u0001 \xC3\xA9 "
            "\xE5\x8A\x9B\",0.30000000000000004,null,null,true,5e-324]");
}

// ---- summary ----------------------------------------------------------------------------------

TEST(Summary, TableForTwoScenarios) {
  // RTF: 20 / 1.25 = 16.0 and 2.5 / 0.5 = 5.0; totals 22.5 s simulated in 1.75 s.
  EXPECT_EQ(
      hil::report::summaryTable(sampleResults()),
      "scenario     criteria  simulated s    wall s     RTF  result\n"
      "push-reflex       1/1       20.000     1.250    16.0  PASS\n"
      "link-outage       0/1        2.500     0.500     5.0  FAIL\n"
      "    FAIL hold (holds_pose): expected drift <= 0.005 m, actual 0.012 m, at t = 2.250 s\n"
      "    broke off at t = 2.500 s of 10.000 s: killed by signal 11 (SIGSEGV)\n"
      "2 scenarios: 1 passed, 1 failed; 1/2 criteria passed; 22.500 s simulated in 1.750 s\n");
}

TEST(Summary, WideNamesZeroWallTimeAndTerminalSafety) {
  ScenarioResult r;
  r.name =
      "\xC3\xA9t\xC3\xA9-\x1b[2J-long-scenario-name";  // é t é - (4) + \x1b (4) + [2J (3) + 19: 30 columns
  r.completed = true;
  r.simulated_s = 1.0;
  r.wall_s = 0.0;
  EXPECT_EQ(
      hil::report::summaryTable({r}),
      "scenario" + std::string(22 + 2, ' ') +
          "criteria  simulated s    wall s     RTF  result\n"
          "\xC3\xA9t\xC3\xA9-\\x1b[2J-long-scenario-name       0/0        1.000     0.000       -  "
          "PASS\n"
          "1 scenario: 1 passed, 0 failed; 0/0 criteria passed; 1.000 s simulated in 0.000 s\n");
  EXPECT_EQ(hil::report::terminalSafe("a\nb\x7f\xC2\x9B"
                                      "c\xFF"),
            "a\\x0ab\\x7f\\xc2\\x9bc\\xff");
  // A tab is a control too; UTF-8 text is kept, a truncated sequence escaped byte by byte.
  EXPECT_EQ(hil::report::terminalSafe("\t\xC3\xA9\xE5\x8A"), "\\x09\xC3\xA9\\xe5\\x8a");
}
