#include "hil/record/scene.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace hil::record {

namespace {

// Longest number written: 9 significant digits in general form ("-1.23456789e-308").
constexpr std::size_t kMaxNumberChars = 24;

bool validFrameChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '/' || c == '.' || c == '#' || c == '-';
}

void checkFrame(const std::string& name) {
  if (name.empty()) throw std::invalid_argument("SceneRecorder: empty frame name");
  if (!std::all_of(name.begin(), name.end(), validFrameChar)) {
    // Names go into JSON strings unescaped: the character set keeps that safe.
    throw std::invalid_argument("SceneRecorder: frame name '" + name +
                                "' has a character outside [A-Za-z0-9_/.#-]");
  }
}

/// A fixed buffer: appends until it is full, then only remembers that it overflowed.
class FixedSink {
 public:
  FixedSink(char* begin, char* end) noexcept : begin_(begin), at_(begin), end_(end) {}
  void append(const char* data, std::size_t size) noexcept {
    if (overflow_ || static_cast<std::size_t>(end_ - at_) < size) {
      overflow_ = true;
      return;
    }
    std::memcpy(at_, data, size);
    at_ += size;
  }
  [[nodiscard]] bool ok() const noexcept { return !overflow_; }
  [[nodiscard]] std::string_view text() const noexcept {
    return {begin_, static_cast<std::size_t>(at_ - begin_)};
  }

 private:
  char* begin_;
  char* at_;
  char* end_;
  bool overflow_{false};
};

/// A growing string (the once-only messages).
class StringSink {
 public:
  void append(const char* data, std::size_t size) { s_.append(data, size); }
  [[nodiscard]] const std::string& text() const noexcept { return s_; }

 private:
  std::string s_;
};

/// JSON pieces of Foxglove's message types over either sink.
template <typename Sink>
class Json {
 public:
  explicit Json(Sink& sink) : sink_(sink) {}
  Json& raw(std::string_view s) {
    sink_.append(s.data(), s.size());
    return *this;
  }
  Json& num(double v) {
    // JSON has no NaN or infinity and Foxglove's schemas say "number": a non-finite value (a
    // pose never is one) is written as 0 rather than breaking the message.
    if (!std::isfinite(v)) v = 0.0;
    char buf[kMaxNumberChars + 8];
    const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 9);
    sink_.append(buf, static_cast<std::size_t>(r.ptr - buf));
    return *this;
  }
  Json& uint(std::uint64_t v) {
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    sink_.append(buf, static_cast<std::size_t>(r.ptr - buf));
    return *this;
  }
  /// foxglove "time": {"sec", "nsec"}.
  Json& time(std::int64_t t_ns) {
    const auto t = static_cast<std::uint64_t>(std::max<std::int64_t>(t_ns, 0));
    raw("{\"sec\":").uint(t / 1'000'000'000U).raw(",\"nsec\":").uint(t % 1'000'000'000U);
    return raw("}");
  }
  Json& vec3(const std::array<double, 3>& v) {
    raw("{\"x\":").num(v[0]).raw(",\"y\":").num(v[1]).raw(",\"z\":").num(v[2]);
    return raw("}");
  }
  Json& quat(const std::array<double, 4>& q) {
    raw("{\"x\":").num(q[0]).raw(",\"y\":").num(q[1]).raw(",\"z\":").num(q[2]);
    return raw(",\"w\":").num(q[3]).raw("}");
  }
  /// foxglove.Pose.
  Json& pose(const ScenePose& p) {
    raw("{\"position\":").vec3(p.p).raw(",\"orientation\":").quat(p.q);
    return raw("}");
  }
  Json& color(const SceneColor& c) {
    raw("{\"r\":").num(c.r).raw(",\"g\":").num(c.g).raw(",\"b\":").num(c.b);
    return raw(",\"a\":").num(c.a).raw("}");
  }

 private:
  Sink& sink_;
};

// The contacts' look: red dots of 1 cm, arrows 4 mm thick.
constexpr SceneColor kContactColor{0.86, 0.12, 0.12, 1.0};
constexpr double kDotDiameter = 0.01;
constexpr double kShaftDiameter = 0.004;
constexpr double kHeadLength = 0.012;
constexpr double kHeadDiameter = 0.009;

/// The rotation taking +x (a Foxglove arrow's direction) onto the unit vector n: the half-way
/// quaternion (w, v) = normalise(1 + x.n, x cross n); opposite to x, a half turn about z.
std::array<double, 4> arrowRotation(const std::array<double, 3>& n) noexcept {
  const double w = 1.0 + n[0];
  const double vy = -n[2];
  const double vz = n[1];
  const double norm = std::sqrt(w * w + vy * vy + vz * vz);
  if (norm < 1e-9) return {0.0, 0.0, 1.0, 0.0};
  return {0.0, vy / norm, vz / norm, w / norm};
}

/// The entity's fields before and after its primitive lists: every field of the schema is
/// written, empty lists too, so no reader has to fill in defaults.
template <typename Sink>
void entityHead(Json<Sink>& j, std::int64_t t_ns, std::string_view frame, std::string_view id,
                bool frame_locked) {
  j.raw("{\"timestamp\":").time(t_ns).raw(",\"frame_id\":\"").raw(frame).raw("\",\"id\":\"");
  j.raw(id).raw("\",\"lifetime\":{\"sec\":0,\"nsec\":0},\"frame_locked\":");
  j.raw(frame_locked ? "true" : "false");
}

std::string_view kindName(SceneShape::Kind k) {
  switch (k) {
    case SceneShape::Kind::kCube: return "cubes";
    case SceneShape::Kind::kSphere: return "spheres";
    case SceneShape::Kind::kCylinder: return "cylinders";
    case SceneShape::Kind::kTriangles: return "triangles";
  }
  return "cubes";
}

template <typename Sink>
void shape(Json<Sink>& j, const SceneShape& s) {
  j.raw("{\"pose\":").pose(s.pose);
  switch (s.kind) {
    case SceneShape::Kind::kCube:
    case SceneShape::Kind::kSphere: j.raw(",\"size\":").vec3(s.size); break;
    case SceneShape::Kind::kCylinder:
      j.raw(",\"size\":").vec3(s.size).raw(",\"bottom_scale\":1,\"top_scale\":1");
      break;
    case SceneShape::Kind::kTriangles: {
      j.raw(",\"points\":[");
      for (std::size_t i = 0; i < s.points.size(); ++i) {
        if (i > 0) j.raw(",");
        j.vec3(s.points[i]);
      }
      j.raw("],\"colors\":[],\"indices\":[]");
      break;
    }
  }
  j.raw(",\"color\":").color(s.color).raw("}");
}

// JSON Schema pieces for the two documents (types of the fields written; see the header).
constexpr std::string_view kTimeSchema =
    R"({"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},)"
    R"("nsec":{"type":"integer","minimum":0,"maximum":999999999}}})";
constexpr std::string_view kDurationSchema =
    R"({"type":"object","title":"duration","properties":{"sec":{"type":"integer"},)"
    R"("nsec":{"type":"integer","minimum":0,"maximum":999999999}}})";

std::string numbers(std::string_view title, std::initializer_list<const char*> keys) {
  std::string s = R"({"type":"object","title":")" + std::string(title) + R"(","properties":{)";
  bool first = true;
  for (const char* k : keys) {
    if (!first) s += ",";
    first = false;
    s += "\"" + std::string(k) + R"(":{"type":"number"})";
  }
  return s + "}}";
}
std::string vector3Schema() { return numbers("foxglove.Vector3", {"x", "y", "z"}); }
std::string quaternionSchema() { return numbers("foxglove.Quaternion", {"x", "y", "z", "w"}); }
std::string colorSchema() { return numbers("foxglove.Color", {"r", "g", "b", "a"}); }
std::string poseSchema() {
  return R"({"type":"object","title":"foxglove.Pose","properties":{"position":)" + vector3Schema() +
         R"(,"orientation":)" + quaternionSchema() + "}}";
}
std::string arrayOf(const std::string& items) {
  return R"({"type":"array","items":)" + items + "}";
}

}  // namespace

SceneRecorder::SceneRecorder(McapWriter& writer, std::vector<std::string> moving_frames,
                             std::size_t max_contacts)
    : writer_(writer), max_contacts_(max_contacts) {
  std::size_t bound = 64;
  for (const std::string& f : moving_frames) {
    checkFrame(f);
    frames_.push_back(",\"parent_frame_id\":\"" + std::string(kWorldFrame) +
                      "\",\"child_frame_id\":\"" + f + "\",\"translation\":");
    // Timestamp (at most 60), the middle part, 7 numbers and the braces and keys around them.
    bound += frames_.back().size() + 60 + 7 * kMaxNumberChars + 120;
  }
  // A contact: a sphere and an arrow, 18 numbers and about 400 characters of keys.
  const std::size_t contacts_bound = 600 + max_contacts * (18 * kMaxNumberChars + 500);
  buffer_.resize(std::max(bound, contacts_bound));

  const std::uint16_t tf =
      writer_.addSchema("foxglove.FrameTransforms", "jsonschema", frameTransformsSchema());
  const std::uint16_t su =
      writer_.addSchema("foxglove.SceneUpdate", "jsonschema", sceneUpdateSchema());
  transforms_ = writer_.addChannel(tf, "/scene/transforms", "json",
                                   {{"description", "pose of every moving link and object in W"}});
  static_transforms_ =
      writer_.addChannel(tf, "/scene/transforms_static", "json",
                         {{"description", "pose of every static part in W, once at t = 0"}});
  bodies_ = writer_.addChannel(
      su, "/scene/bodies", "json",
      {{"description", "collision shapes of every link and object, on their frames, at t = 0"}});
  contacts_ = writer_.addChannel(
      su, "/scene/contacts", "json",
      {{"description", "contact points of the last step, arrow 5 mm per N of normal force"}});
}

std::string SceneRecorder::error() const {
  return reject_.empty() ? writer_.error() : std::string(reject_);
}

bool SceneRecorder::writeStatic(std::int64_t t_ns,
                                const std::vector<std::pair<std::string, ScenePose>>& frames,
                                const std::vector<SceneEntityShapes>& entities) {
  const auto t = static_cast<std::uint64_t>(std::max<std::int64_t>(t_ns, 0));
  StringSink tf;
  Json<StringSink> j(tf);
  j.raw("{\"transforms\":[");
  for (std::size_t i = 0; i < frames.size(); ++i) {
    checkFrame(frames[i].first);
    if (i > 0) j.raw(",");
    j.raw("{\"timestamp\":").time(t_ns).raw(",\"parent_frame_id\":\"").raw(kWorldFrame);
    j.raw("\",\"child_frame_id\":\"").raw(frames[i].first).raw("\",\"translation\":");
    j.vec3(frames[i].second.p).raw(",\"rotation\":").quat(frames[i].second.q).raw("}");
  }
  j.raw("]}");
  static_transforms_text_ = tf.text();
  if (!writer_.write(static_transforms_, t, t, static_transforms_text_)) return false;

  StringSink su;
  Json<StringSink> k(su);
  k.raw("{\"deletions\":[],\"entities\":[");
  for (std::size_t e = 0; e < entities.size(); ++e) {
    const SceneEntityShapes& entity = entities[e];
    checkFrame(entity.frame);
    if (e > 0) k.raw(",");
    entityHead(k, t_ns, entity.frame, entity.frame, true);
    k.raw(",\"metadata\":[");
    for (std::size_t m = 0; m < entity.metadata.size(); ++m) {
      if (m > 0) k.raw(",");
      // Keys and values are hil's own words (no quotes or backslashes).
      k.raw("{\"key\":\"").raw(entity.metadata[m].first).raw("\",\"value\":\"");
      k.raw(entity.metadata[m].second).raw("\"}");
    }
    k.raw("],\"arrows\":[]");
    for (const SceneShape::Kind kind :
         {SceneShape::Kind::kCube, SceneShape::Kind::kSphere, SceneShape::Kind::kCylinder}) {
      k.raw(",\"").raw(kindName(kind)).raw("\":[");
      bool first = true;
      for (const SceneShape& s : entity.shapes) {
        if (s.kind != kind) continue;
        if (!first) k.raw(",");
        first = false;
        shape(k, s);
      }
      k.raw("]");
    }
    k.raw(",\"lines\":[],\"triangles\":[");
    bool first = true;
    for (const SceneShape& s : entity.shapes) {
      if (s.kind != SceneShape::Kind::kTriangles) continue;
      if (!first) k.raw(",");
      first = false;
      shape(k, s);
    }
    k.raw("],\"texts\":[],\"models\":[]}");
  }
  k.raw("]}");
  bodies_text_ = su.text();
  return writer_.write(bodies_, t, t, bodies_text_);
}

bool SceneRecorder::repeatStatic(std::int64_t t_ns) noexcept {
  if (bodies_text_.empty()) return true;
  if (t_ns < 0) {
    if (reject_.empty()) reject_ = "SceneRecorder: negative time";
    return false;
  }
  const auto t = static_cast<std::uint64_t>(t_ns);
  return writer_.write(static_transforms_, t, t, static_transforms_text_) &&
         writer_.write(bodies_, t, t, bodies_text_);
}

bool SceneRecorder::recordTransforms(std::int64_t t_ns, std::span<const ScenePose> poses) noexcept {
  if (poses.size() != frames_.size()) {
    if (reject_.empty()) reject_ = "SceneRecorder: wrong number of poses";
    return false;
  }
  if (t_ns < 0) {
    if (reject_.empty()) reject_ = "SceneRecorder: negative time";
    return false;
  }
  FixedSink sink(buffer_.data(), buffer_.data() + buffer_.size());
  Json<FixedSink> j(sink);
  j.raw("{\"transforms\":[");
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (i > 0) j.raw(",");
    j.raw("{\"timestamp\":").time(t_ns).raw(frames_[i]).vec3(poses[i].p);
    j.raw(",\"rotation\":").quat(poses[i].q).raw("}");
  }
  j.raw("]}");
  if (!sink.ok()) {
    if (reject_.empty()) reject_ = "SceneRecorder: transforms do not fit their buffer";
    return false;
  }
  const auto t = static_cast<std::uint64_t>(t_ns);
  return writer_.write(transforms_, t, t, sink.text());
}

bool SceneRecorder::recordContacts(std::int64_t t_ns,
                                   std::span<const SceneContact> contacts) noexcept {
  if (t_ns < 0) {
    if (reject_.empty()) reject_ = "SceneRecorder: negative time";
    return false;
  }
  const std::size_t n = std::min(contacts.size(), max_contacts_);
  FixedSink sink(buffer_.data(), buffer_.data() + buffer_.size());
  Json<FixedSink> j(sink);
  j.raw("{\"deletions\":[],\"entities\":[");
  entityHead(j, t_ns, kWorldFrame, "contacts", false);
  j.raw(",\"metadata\":[],\"arrows\":[");
  for (std::size_t i = 0; i < n; ++i) {
    const SceneContact& c = contacts[i];
    // Shaft and head together are the arrow's length, so it reads as the force; a short arrow
    // gets a shorter head.
    const double length = std::clamp(c.force * kArrowPerNewton, 0.0, kArrowMax);
    const double head = std::min(kHeadLength, 0.3 * length);
    if (i > 0) j.raw(",");
    j.raw("{\"pose\":").pose({c.p_W, arrowRotation(c.n_W)});
    j.raw(",\"shaft_length\":").num(length - head);
    j.raw(",\"shaft_diameter\":").num(kShaftDiameter).raw(",\"head_length\":").num(head);
    j.raw(",\"head_diameter\":").num(kHeadDiameter).raw(",\"color\":").color(kContactColor);
    j.raw("}");
  }
  j.raw("],\"cubes\":[],\"spheres\":[");
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) j.raw(",");
    j.raw("{\"pose\":").pose({contacts[i].p_W, {0.0, 0.0, 0.0, 1.0}});
    j.raw(",\"size\":").vec3({kDotDiameter, kDotDiameter, kDotDiameter});
    j.raw(",\"color\":").color(kContactColor).raw("}");
  }
  j.raw("],\"cylinders\":[],\"lines\":[],\"triangles\":[],\"texts\":[],\"models\":[]}]}");
  if (!sink.ok()) {
    if (reject_.empty()) reject_ = "SceneRecorder: contacts do not fit their buffer";
    return false;
  }
  const auto t = static_cast<std::uint64_t>(t_ns);
  return writer_.write(contacts_, t, t, sink.text());
}

std::string SceneRecorder::formatTransforms(std::int64_t t_ns,
                                            const std::vector<std::string>& frames,
                                            std::span<const ScenePose> poses) {
  StringSink s;
  Json<StringSink> j(s);
  j.raw("{\"transforms\":[");
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (i > 0) j.raw(",");
    j.raw("{\"timestamp\":").time(t_ns).raw(",\"parent_frame_id\":\"").raw(kWorldFrame);
    j.raw("\",\"child_frame_id\":\"").raw(frames.at(i)).raw("\",\"translation\":");
    j.vec3(poses[i].p).raw(",\"rotation\":").quat(poses[i].q).raw("}");
  }
  j.raw("]}");
  return s.text();
}

std::string SceneRecorder::frameTransformsSchema() {
  const std::string transform =
      R"({"type":"object","title":"foxglove.FrameTransform","properties":{"timestamp":)" +
      std::string(kTimeSchema) +
      R"(,"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},)"
      R"("translation":)" +
      vector3Schema() + R"(,"rotation":)" + quaternionSchema() + "}}";
  return R"({"type":"object","title":"foxglove.FrameTransforms","properties":{"transforms":)" +
         arrayOf(transform) + "}}";
}

std::string SceneRecorder::sceneUpdateSchema() {
  const std::string pose = poseSchema();
  const std::string color = colorSchema();
  const std::string vec3 = vector3Schema();
  const std::string point3 = numbers("foxglove.Point3", {"x", "y", "z"});
  const auto primitive = [&](std::string_view title, const std::string& fields) {
    return arrayOf(R"({"type":"object","title":")" + std::string(title) +
                   R"(","properties":{"pose":)" + pose + fields + R"(,"color":)" + color + "}}");
  };
  const std::string arrows =
      primitive("foxglove.ArrowPrimitive",
                R"(,"shaft_length":{"type":"number"},"shaft_diameter":{"type":"number"},)"
                R"("head_length":{"type":"number"},"head_diameter":{"type":"number"})");
  const std::string cubes = primitive("foxglove.CubePrimitive", ",\"size\":" + vec3);
  const std::string spheres = primitive("foxglove.SpherePrimitive", ",\"size\":" + vec3);
  const std::string cylinders =
      primitive("foxglove.CylinderPrimitive", ",\"size\":" + vec3 +
                                                  R"(,"bottom_scale":{"type":"number"},)"
                                                  R"("top_scale":{"type":"number"})");
  const std::string triangles =
      primitive("foxglove.TriangleListPrimitive",
                ",\"points\":" + arrayOf(point3) + ",\"colors\":" + arrayOf(color) +
                    R"(,"indices":{"type":"array","items":{"type":"integer","minimum":0}})");
  const std::string lines = primitive(
      "foxglove.LinePrimitive",
      R"(,"type":{"type":"integer","minimum":0,"maximum":2},"thickness":{"type":"number"},)"
      R"("scale_invariant":{"type":"boolean"},"points":)" +
          arrayOf(point3) + ",\"colors\":" + arrayOf(color) +
          R"(,"indices":{"type":"array","items":{"type":"integer","minimum":0}})");
  const std::string texts = primitive(
      "foxglove.TextPrimitive", R"(,"billboard":{"type":"boolean"},"font_size":{"type":"number"},)"
                                R"("scale_invariant":{"type":"boolean"},"text":{"type":"string"})");
  const std::string models = primitive(
      "foxglove.ModelPrimitive",
      ",\"scale\":" + vec3 +
          R"(,"override_color":{"type":"boolean"},"url":{"type":"string"},)"
          R"("media_type":{"type":"string"},"data":{"type":"string","contentEncoding":"base64"})");
  const std::string entity =
      R"({"type":"object","title":"foxglove.SceneEntity","properties":{"timestamp":)" +
      std::string(kTimeSchema) +
      R"(,"frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":)" +
      std::string(kDurationSchema) + R"(,"frame_locked":{"type":"boolean"},"metadata":)" +
      arrayOf(R"({"type":"object","title":"foxglove.KeyValuePair","properties":)"
              R"({"key":{"type":"string"},"value":{"type":"string"}}})") +
      ",\"arrows\":" + arrows + ",\"cubes\":" + cubes + ",\"spheres\":" + spheres +
      ",\"cylinders\":" + cylinders + ",\"lines\":" + lines + ",\"triangles\":" + triangles +
      ",\"texts\":" + texts + ",\"models\":" + models + "}}";
  const std::string deletion =
      R"({"type":"object","title":"foxglove.SceneEntityDeletion","properties":{"timestamp":)" +
      std::string(kTimeSchema) +
      R"(,"type":{"type":"integer","minimum":0,"maximum":1},"id":{"type":"string"}}})";
  return R"({"type":"object","title":"foxglove.SceneUpdate","properties":{"deletions":)" +
         arrayOf(deletion) + ",\"entities\":" + arrayOf(entity) + "}}";
}

}  // namespace hil::record
