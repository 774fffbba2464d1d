#include "hil/render/renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

// OSMesa's header pulls in GL/gl.h; the fixed-function pipeline is all this renderer needs
// (vertex arrays, one light, colour material), and it is what OSMesa offers without extensions.
#include <GL/osmesa.h>

namespace hil::render {

namespace {

using Eigen::Matrix4d;
using Eigen::Vector3d;
using Eigen::Vector3f;

/// Interleaved position + normal, what glInterleavedArrays(GL_N3F_V3F) takes.
struct Vertex {
  float nx, ny, nz;
  float x, y, z;
};
using Mesh = std::vector<Vertex>;

void addTriangle(Mesh& m, const Vector3f& a, const Vector3f& b, const Vector3f& c,
                 const Vector3f& na, const Vector3f& nb, const Vector3f& nc) {
  m.push_back({na.x(), na.y(), na.z(), a.x(), a.y(), a.z()});
  m.push_back({nb.x(), nb.y(), nb.z(), b.x(), b.y(), b.z()});
  m.push_back({nc.x(), nc.y(), nc.z(), c.x(), c.y(), c.z()});
}

/// The cube [-1, 1]^3, flat normals.
Mesh unitBox() {
  Mesh m;
  for (int axis = 0; axis < 3; ++axis) {
    for (const float sign : {-1.0F, 1.0F}) {
      Vector3f n = Vector3f::Zero();
      n[axis] = sign;
      // Two in-plane directions so that (u x v) = n: counter-clockwise seen from outside.
      Vector3f u = Vector3f::Zero(), v = Vector3f::Zero();
      u[(axis + 1) % 3] = 1.0F;
      v[(axis + 2) % 3] = 1.0F;
      if (sign < 0) std::swap(u, v);
      const Vector3f c = n;
      const Vector3f p00 = c - u - v, p10 = c + u - v, p11 = c + u + v, p01 = c - u + v;
      addTriangle(m, p00, p10, p11, n, n, n);
      addTriangle(m, p00, p11, p01, n, n, n);
    }
  }
  return m;
}

/// Radius 1, z in [-1, 1], `segments` around; smooth side normals, flat caps.
Mesh unitCylinder(int segments) {
  Mesh m;
  const auto ring = [segments](int i) {
    const double a = 2.0 * std::numbers::pi * i / segments;
    return Vector3f(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0.0F);
  };
  const Vector3f top(0, 0, 1), bottom(0, 0, -1);
  for (int i = 0; i < segments; ++i) {
    const Vector3f r0 = ring(i), r1 = ring(i + 1);
    const Vector3f a0 = r0 + bottom, a1 = r1 + bottom, b0 = r0 + top, b1 = r1 + top;
    addTriangle(m, a0, a1, b1, r0, r1, r1);
    addTriangle(m, a0, b1, b0, r0, r1, r0);
    addTriangle(m, top, b0, b1, top, top, top);
    addTriangle(m, bottom, a1, a0, bottom, bottom, bottom);
  }
  return m;
}

/// The unit sphere, smooth normals.
Mesh unitSphere(int stacks, int slices) {
  Mesh m;
  const auto point = [&](int i, int j) {
    const double theta = std::numbers::pi * i / stacks;  // from +z
    const double phi = 2.0 * std::numbers::pi * j / slices;
    return Vector3f(static_cast<float>(std::sin(theta) * std::cos(phi)),
                    static_cast<float>(std::sin(theta) * std::sin(phi)),
                    static_cast<float>(std::cos(theta)));
  };
  for (int i = 0; i < stacks; ++i) {
    for (int j = 0; j < slices; ++j) {
      const Vector3f p00 = point(i, j), p01 = point(i, j + 1), p10 = point(i + 1, j),
                     p11 = point(i + 1, j + 1);
      // The first stack's p00 and p01 are both the north pole, the last one's p10 and p11 the
      // south pole: leave out the triangle that would be degenerate there.
      if (i + 1 < stacks) addTriangle(m, p00, p10, p11, p00, p10, p11);
      if (i > 0) addTriangle(m, p00, p11, p01, p00, p11, p01);
    }
  }
  return m;
}

/// Apex at z = 1, base radius 1 at z = 0.
Mesh unitCone(int segments) {
  Mesh m;
  const Vector3f apex(0, 0, 1), base(0, 0, 0), down(0, 0, -1);
  for (int i = 0; i < segments; ++i) {
    const double a0 = 2.0 * std::numbers::pi * i / segments;
    const double a1 = 2.0 * std::numbers::pi * (i + 1) / segments;
    const Vector3f r0(static_cast<float>(std::cos(a0)), static_cast<float>(std::sin(a0)), 0);
    const Vector3f r1(static_cast<float>(std::cos(a1)), static_cast<float>(std::sin(a1)), 0);
    // Side normal of a cone with slope 1: (r, 1) / sqrt 2.
    const Vector3f n0 = (r0 + Vector3f(0, 0, 1)).normalized(),
                   n1 = (r1 + Vector3f(0, 0, 1)).normalized();
    addTriangle(m, r0, r1, apex, n0, n1, (n0 + n1).normalized());
    addTriangle(m, base, r1, r0, down, down, down);
  }
  return m;
}

/// Column-major 4x4 for glLoadMatrixd / glMultMatrixd (Eigen's default storage is column-major).
void load(const Matrix4d& M) { glLoadMatrixd(M.data()); }
void mult(const Matrix4d& M) { glMultMatrixd(M.data()); }

/// gluPerspective.
Matrix4d perspective(double fovy_deg, double aspect, double zn, double zf) {
  const double f = 1.0 / std::tan(fovy_deg * std::numbers::pi / 360.0);
  Matrix4d P = Matrix4d::Zero();
  P(0, 0) = f / aspect;
  P(1, 1) = f;
  P(2, 2) = (zf + zn) / (zn - zf);
  P(2, 3) = 2.0 * zf * zn / (zn - zf);
  P(3, 2) = -1.0;
  return P;
}

/// gluLookAt: rows s, u, -f, then the eye moved to the origin.
Matrix4d lookAt(const Camera& c) {
  const Vector3d f = (c.target - c.eye).normalized();
  Vector3d s = f.cross(c.up);
  if (s.norm() < 1e-9) s = f.cross(Vector3d::UnitX());  // looking along up: any right will do
  s.normalize();
  const Vector3d u = s.cross(f);
  Matrix4d V = Matrix4d::Identity();
  V.block<1, 3>(0, 0) = s.transpose();
  V.block<1, 3>(1, 0) = u.transpose();
  V.block<1, 3>(2, 0) = -f.transpose();
  V(0, 3) = -s.dot(c.eye);
  V(1, 3) = -u.dot(c.eye);
  V(2, 3) = f.dot(c.eye);
  return V;
}

/// Rotation taking the unit meshes' z axis to `axis` (0 x, 1 y, 2 z) by a cyclic permutation
/// (so it stays a rotation, never a reflection).
Matrix4d axisFrom(int axis) {
  Matrix4d R = Matrix4d::Identity();
  if (axis == 0) {  // z -> x, x -> y, y -> z
    R.block<3, 3>(0, 0) << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  } else if (axis == 1) {  // z -> y, x -> z, y -> x
    R.block<3, 3>(0, 0) << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  }
  return R;
}

Matrix4d scale(double sx, double sy, double sz) {
  Matrix4d S = Matrix4d::Identity();
  S(0, 0) = sx;
  S(1, 1) = sy;
  S(2, 2) = sz;
  return S;
}

Matrix4d translate(const Vector3d& t) {
  Matrix4d T = Matrix4d::Identity();
  T.block<3, 1>(0, 3) = t;
  return T;
}

void draw(const Mesh& m) {
  glInterleavedArrays(GL_N3F_V3F, 0, m.data());
  glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(m.size()));
}

void colour(Rgb c) { glColor3ub(c.r, c.g, c.b); }

}  // namespace

struct Renderer::Impl {
  int width{0}, height{0};
  OSMesaContext ctx{nullptr};
  std::vector<std::uint8_t> rgba;
  Mesh box = unitBox();
  Mesh cylinder = unitCylinder(32);
  Mesh sphere = unitSphere(16, 32);
  Mesh cone = unitCone(16);
  Mesh scratch;  ///< a convex mesh's triangles with normals

  void makeCurrent() {
    if (!OSMesaMakeCurrent(ctx, rgba.data(), GL_UNSIGNED_BYTE, width, height)) {
      throw RenderError("render: OSMesaMakeCurrent failed");
    }
    // Row 0 of the buffer is the top of the image (not OpenGL's bottom-up order).
    OSMesaPixelStore(OSMESA_Y_UP, 0);
  }

  void drawPrimitive(const Primitive& p) {
    glPushMatrix();
    mult(p.X_WP.matrix());
    colour(p.colour);
    switch (p.kind) {
      case Primitive::Kind::kBox:
        mult(scale(p.half_extents.x(), p.half_extents.y(), p.half_extents.z()));
        draw(box);
        break;
      case Primitive::Kind::kCylinder:
        mult(axisFrom(p.axis) * scale(p.radius, p.radius, p.half_length));
        draw(cylinder);
        break;
      case Primitive::Kind::kSphere:
        mult(scale(p.radius, p.radius, p.radius));
        draw(sphere);
        break;
      case Primitive::Kind::kCapsule: {
        const Matrix4d A = axisFrom(p.axis);
        glPushMatrix();
        mult(A * scale(p.radius, p.radius, p.half_length));
        draw(cylinder);
        glPopMatrix();
        for (const double end : {-p.half_length, p.half_length}) {
          glPushMatrix();
          mult(A * translate(Vector3d(0, 0, end)) * scale(p.radius, p.radius, p.radius));
          draw(sphere);
          glPopMatrix();
        }
        break;
      }
      case Primitive::Kind::kMesh:
        if (p.triangles) drawConvex(*p.triangles);
        break;
    }
    glPopMatrix();
  }

  /// Flat-shaded triangles of a convex hull. The hull's winding is not known, so each normal
  /// is turned to point away from the centroid, which for a convex body is outward.
  void drawConvex(const std::vector<Vector3f>& tri) {
    if (tri.size() < 3) return;
    Vector3f centroid = Vector3f::Zero();
    for (const Vector3f& v : tri) centroid += v;
    centroid /= static_cast<float>(tri.size());
    scratch.clear();
    for (std::size_t i = 0; i + 2 < tri.size(); i += 3) {
      Vector3f n = (tri[i + 1] - tri[i]).cross(tri[i + 2] - tri[i]);
      if (n.squaredNorm() <= 0.0F) continue;
      n.normalize();
      if (n.dot(tri[i] - centroid) < 0.0F) n = -n;
      addTriangle(scratch, tri[i], tri[i + 1], tri[i + 2], n, n, n);
    }
    draw(scratch);
  }

  void drawFloor(double z) {
    // A large quad and a 0.5 m grid just above it (polygon offset keeps the lines in front).
    const double e = 8.0;
    glNormal3f(0, 0, 1);
    colour(palette::kFloor);
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(1.0F, 1.0F);
    glBegin(GL_QUADS);
    glVertex3d(-e, -e, z);
    glVertex3d(e, -e, z);
    glVertex3d(e, e, z);
    glVertex3d(-e, e, z);
    glEnd();
    glDisable(GL_POLYGON_OFFSET_FILL);
    colour(palette::kGrid);
    glBegin(GL_LINES);
    for (double x = -e; x <= e + 1e-9; x += 0.5) {
      glVertex3d(x, -e, z);
      glVertex3d(x, e, z);
      glVertex3d(-e, x, z);
      glVertex3d(e, x, z);
    }
    glEnd();
  }

  void drawContact(const ContactMark& c, const RenderOptions& o) {
    colour(palette::kContact);
    glPushMatrix();
    mult(translate(c.p_W) * scale(0.006, 0.006, 0.006));
    draw(sphere);
    glPopMatrix();
    if (c.force < o.min_arrow_force) return;
    const double length = std::min(o.max_arrow, c.force * o.force_scale);
    const Vector3d n = c.n_W.normalized();
    // A frame whose z is the normal.
    Eigen::Matrix3d R;
    const Vector3d x =
        (std::abs(n.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY()).cross(n).normalized();
    R.col(0) = x;
    R.col(1) = n.cross(x);
    R.col(2) = n;
    Matrix4d X = Matrix4d::Identity();
    X.block<3, 3>(0, 0) = R;
    X.block<3, 1>(0, 3) = c.p_W;
    const double head = std::min(0.03, 0.4 * length);
    const double shaft = length - head;
    glPushMatrix();
    mult(X * translate(Vector3d(0, 0, shaft / 2)) * scale(0.005, 0.005, shaft / 2));
    draw(cylinder);
    glPopMatrix();
    glPushMatrix();
    mult(X * translate(Vector3d(0, 0, shaft)) * scale(0.012, 0.012, head));
    draw(cone);
    glPopMatrix();
  }
};

Renderer::Renderer(int width, int height) : impl_(std::make_unique<Impl>()) {
  if (width <= 0 || height <= 0 || width > 8192 || height > 8192) {
    throw RenderError("render: image size " + std::to_string(width) + "x" + std::to_string(height) +
                      " out of range (1..8192)");
  }
  impl_->width = width;
  impl_->height = height;
  impl_->rgba.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4U, 0);
  impl_->ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  if (!impl_->ctx) {
    throw RenderError(
        "render: OSMesa could not create an RGBA context with a 24-bit depth "
        "buffer (is libosmesa6 installed?)");
  }
}

Renderer::~Renderer() {
  if (impl_ && impl_->ctx) OSMesaDestroyContext(impl_->ctx);
}

int Renderer::width() const noexcept { return impl_->width; }
int Renderer::height() const noexcept { return impl_->height; }

std::string Renderer::rendererName() const {
  impl_->makeCurrent();
  const auto* s = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  return s ? s : "";
}

Image Renderer::render(const Scene& scene, const Camera& camera, const RenderOptions& options) {
  Image out;
  render(scene, camera, options, out);
  return out;
}

void Renderer::render(const Scene& scene, const Camera& camera, const RenderOptions& options,
                      Image& out) {
  Impl& r = *impl_;
  r.makeCurrent();
  glViewport(0, 0, r.width, r.height);
  const Rgb bg = palette::kBackground;
  glClearColor(static_cast<float>(bg.r) / 255.0F, static_cast<float>(bg.g) / 255.0F,
               static_cast<float>(bg.b) / 255.0F, 1.0F);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);
  glShadeModel(GL_SMOOTH);
  glEnable(GL_NORMALIZE);  // the unit meshes are scaled non-uniformly

  glMatrixMode(GL_PROJECTION);
  load(perspective(camera.fovy_deg, static_cast<double>(r.width) / r.height, camera.near_m,
                   camera.far_m));
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  // The headlight: a directional light along the view axis, set in eye coordinates. Ambient
  // 0.35 + diffuse 0.65 = 1: a face seen straight on shows exactly its colour.
  const std::array<float, 4> light_dir{0.0F, 0.0F, 1.0F, 0.0F};
  const std::array<float, 4> ambient{0.35F, 0.35F, 0.35F, 1.0F};
  const std::array<float, 4> diffuse{0.65F, 0.65F, 0.65F, 1.0F};
  const std::array<float, 4> none{0.0F, 0.0F, 0.0F, 1.0F};
  glEnable(GL_LIGHTING);
  glEnable(GL_LIGHT0);
  glLightfv(GL_LIGHT0, GL_POSITION, light_dir.data());
  glLightfv(GL_LIGHT0, GL_AMBIENT, ambient.data());
  glLightfv(GL_LIGHT0, GL_DIFFUSE, diffuse.data());
  glLightfv(GL_LIGHT0, GL_SPECULAR, none.data());
  glLightModelfv(GL_LIGHT_MODEL_AMBIENT, none.data());
  glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);  // inside faces (a camera in a box) lit too
  glEnable(GL_COLOR_MATERIAL);
  glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
  load(lookAt(camera));

  if (scene.floor) r.drawFloor(scene.floor_z);
  for (const Primitive& p : scene.primitives) r.drawPrimitive(p);
  if (options.contacts) {
    for (const ContactMark& c : scene.contacts) r.drawContact(c, options);
  }
  glFinish();
  if (glGetError() != GL_NO_ERROR) throw RenderError("render: OpenGL reported an error");

  out.width = r.width;
  out.height = r.height;
  out.rgb.resize(static_cast<std::size_t>(r.width) * static_cast<std::size_t>(r.height) * 3U);
  const std::size_t n = static_cast<std::size_t>(r.width) * static_cast<std::size_t>(r.height);
  for (std::size_t i = 0; i < n; ++i) {
    out.rgb[3 * i] = r.rgba[4 * i];
    out.rgb[3 * i + 1] = r.rgba[4 * i + 1];
    out.rgb[3 * i + 2] = r.rgba[4 * i + 2];
  }
}

}  // namespace hil::render
