#include "stereomap/ros/bag_input.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>

#include <opencv2/imgproc.hpp>

#include "stereomap/core/files.h"
#include "stereomap/io/images.h"
#include "stereomap/ros/stereo_frames.h"

namespace stereomap::ros {

namespace fs = std::filesystem;

namespace {

using Matrix3 = std::array<double, 9>;  // row-major
using Vector3 = std::array<double, 3>;

// Bag values go through metres, radians and quaternions; kept to 1e-6 of stereomap's units
// (mm, degrees), a value written from a data set reads back as the same double, so a bag maps
// exactly as the folder it was made from.
double snap(double v) { return snap_micro(v); }

Matrix3 matrix_of(const std::array<double, 4>& q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const double x = q[0] / n, y = q[1] / n, z = q[2] / n, w = q[3] / n;
  return {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
          2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
          2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
}

// Shepperd's method: the largest of w, x, y, z is found first, so no division is by a small number.
std::array<double, 4> quaternion_of(const Matrix3& m) {
  const double trace = m[0] + m[4] + m[8];
  std::array<double, 4> q{};  // x, y, z, w
  if (trace > 0) {
    const double s = 2 * std::sqrt(1 + trace);
    q = {(m[7] - m[5]) / s, (m[2] - m[6]) / s, (m[3] - m[1]) / s, s / 4};
  } else if (m[0] > m[4] && m[0] > m[8]) {
    const double s = 2 * std::sqrt(1 + m[0] - m[4] - m[8]);
    q = {s / 4, (m[1] + m[3]) / s, (m[2] + m[6]) / s, (m[7] - m[5]) / s};
  } else if (m[4] > m[8]) {
    const double s = 2 * std::sqrt(1 + m[4] - m[0] - m[8]);
    q = {(m[1] + m[3]) / s, s / 4, (m[5] + m[7]) / s, (m[2] - m[6]) / s};
  } else {
    const double s = 2 * std::sqrt(1 + m[8] - m[0] - m[4]);
    q = {(m[2] + m[6]) / s, (m[5] + m[7]) / s, s / 4, (m[3] - m[1]) / s};
  }
  if (q[3] < 0) q = {-q[0], -q[1], -q[2], -q[3]};  // one of q and −q: w ≥ 0
  return q;
}

Matrix3 multiply(const Matrix3& a, const Matrix3& b) {
  Matrix3 c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) c[i * 3 + j] += a[i * 3 + k] * b[k * 3 + j];
  return c;
}

Vector3 apply(const Matrix3& m, const Vector3& v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}

// parent → child, then child → grandchild: parent → grandchild.
TransformMsg compose(const TransformMsg& a, const TransformMsg& b) {
  const Matrix3 ra = matrix_of(a.rotation_xyzw);
  const Vector3 t = apply(ra, b.translation_m);
  TransformMsg c;
  c.parent = a.parent;
  c.child = b.child;
  c.translation_m = {a.translation_m[0] + t[0], a.translation_m[1] + t[1], a.translation_m[2] + t[2]};
  c.rotation_xyzw = quaternion_of(multiply(ra, matrix_of(b.rotation_xyzw)));
  return c;
}

std::string topics_found(const BagReader& bag) {
  std::string out;
  for (const BagTopic& t : bag.topics()) {
    out += (out.empty() ? "" : ", ") + t.name + " (" + t.type + ")";
  }
  return out.empty() ? "none" : out;
}

long messages_on(const BagReader& bag, const std::string& topic) {
  for (const BagTopic& t : bag.topics()) {
    if (t.name == topic) return t.messages;
  }
  return 0;
}

// The image pairs of a bag, in order: a left and a right image with the same header stamp make
// a frame (stereo drivers stamp both images of a pair alike).
class BagSource final : public io::FrameSource {
 public:
  BagSource(BagReader reader, BagTopicOptions topics, PoseTrack poses, int width, int height,
            long size, double rate_hz)
      : reader_(std::move(reader)), topics_(std::move(topics)), poses_(std::move(poses)),
        width_(width), height_(height), size_(size), rate_hz_(rate_hz) {}

  Expected<std::optional<io::StereoFrame>> next() override {
    for (;;) {
      auto m = reader_.next_image();
      if (!m) return m.status();
      if (!m->has_value()) return std::optional<io::StereoFrame>{};
      auto& [is_left, image] = **m;
      auto& mine = is_left ? left_ : right_;
      auto& other = is_left ? right_ : left_;
      auto match = other.find(image.stamp_ns);
      if (match == other.end()) {
        const std::uint64_t stamp = image.stamp_ns;
        mine.insert_or_assign(stamp, std::move(image));
        // An image whose partner never came must not pile up.
        while (mine.size() > kMaxPending) mine.erase(mine.begin());
        continue;
      }
      ImageMsg partner = std::move(match->second);
      other.erase(match);
      const std::uint64_t stamp = image.stamp_ns;
      // Older unpaired images will not be paired now: the bag is in time order.
      left_.erase(left_.begin(), left_.lower_bound(stamp));
      right_.erase(right_.begin(), right_.lower_bound(stamp));
      const ImageMsg& left = is_left ? image : partner;
      const ImageMsg& right = is_left ? partner : image;
      return make_frame(left, right);
    }
  }
  [[nodiscard]] long size() const override { return size_; }
  [[nodiscard]] double rate_hz() const override { return rate_hz_; }

 private:
  static constexpr std::size_t kMaxPending = 64;

  std::string name_of(const ImageMsg& m, const std::string& topic) const {
    return reader_.path() + ": " + topic + " at " + seconds_text(m.stamp_ns);
  }

  Expected<std::optional<io::StereoFrame>> make_frame(const ImageMsg& left, const ImageMsg& right) {
    io::StereoFrame f;
    f.index = index_++;
    if (!first_stamp_) first_stamp_ = left.stamp_ns;
    f.time_s = static_cast<double>(static_cast<long long>(left.stamp_ns - *first_stamp_)) * 1e-9;
    f.name = topics_.left_image + " at " + seconds_text(left.stamp_ns);
    auto l = gray_of_image(left, width_, height_, name_of(left, topics_.left_image));
    if (!l) return l.status();
    auto r = gray_of_image(right, width_, height_, name_of(right, topics_.right_image));
    if (!r) return r.status();
    f.left = *l;
    f.right = *r;
    f.odometry = poses_.at(left.stamp_ns);
    if (!f.odometry) {
      return Status::error(reader_.path() + ": no odometry at " + seconds_text(left.stamp_ns) +
                           " (it covers " + poses_.span() + ")");
    }
    return std::optional<io::StereoFrame>(std::move(f));
  }

  BagReader reader_;
  BagTopicOptions topics_;
  PoseTrack poses_;
  int width_ = 0, height_ = 0;
  long size_ = -1;
  double rate_hz_ = 0.0;
  long index_ = 0;
  std::optional<std::uint64_t> first_stamp_;
  std::map<std::uint64_t, ImageMsg> left_, right_;  // waiting for their partner, by stamp
};

bool is_identity(const std::array<double, 9>& r) {
  for (int i = 0; i < 9; ++i) {
    if (std::abs(r[i] - (i % 4 == 0 ? 1.0 : 0.0)) > 1e-9) return false;
  }
  return true;
}

bool has_distortion(const std::vector<double>& d) {
  return std::any_of(d.begin(), d.end(), [](double v) { return v != 0.0; });
}

// The odometry of the bag: its Odometry topic, else tf odom → base transforms.
Expected<std::vector<PlanarPoseMsg>> odometry_of(const BagReader& bag, const BagTopicOptions& t,
                                                 std::string& source) {
  std::vector<PlanarPoseMsg> poses;
  if (messages_on(bag, t.odom) > 0) {
    auto o = bag.odometry(t.odom);
    if (!o) return o.status();
    poses = std::move(*o);
    source = t.odom;
  } else if (messages_on(bag, t.tf) > 0) {
    auto tf = bag.transforms(t.tf);
    if (!tf) return tf.status();
    for (const TransformMsg& x : *tf) {
      if (x.parent != t.odom_frame || x.child != t.base_frame) continue;
      const auto& q = x.rotation_xyzw;
      poses.push_back({x.stamp_ns, x.translation_m[0], x.translation_m[1],
                       std::atan2(2.0 * (q[3] * q[2] + q[0] * q[1]),
                                  1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]))});
    }
    source = t.tf + " (" + t.odom_frame + " → " + t.base_frame + ")";
  }
  for (std::size_t i = 1; i < poses.size(); ++i) {
    if (poses[i].stamp_ns < poses[i - 1].stamp_ns) {
      return Status::error(bag.path() + ": " + source + ": message " + std::to_string(i + 1) +
                           " is stamped " + seconds_text(poses[i].stamp_ns) + ", before message " +
                           std::to_string(i) + " (" + seconds_text(poses[i - 1].stamp_ns) +
                           "): odometry must not go back in time");
    }
  }
  return poses;
}

}  // namespace

// The chain of /tf_static transforms from `base` down to `frame`, composed; nullopt when the
// frames do not connect.
std::optional<TransformMsg> transform_chain(const std::vector<TransformMsg>& transforms,
                                            const std::string& base, const std::string& frame) {
  std::map<std::string, TransformMsg> parent_of;  // by child; a later transform replaces
  for (const TransformMsg& t : transforms) parent_of[t.child] = t;
  TransformMsg acc;
  acc.parent = frame;
  acc.child = frame;
  std::string at = frame;
  // A tree of a robot has a few levels; the bound also ends a cycle.
  for (int depth = 0; depth < 64; ++depth) {
    if (at == base) return acc;
    auto it = parent_of.find(at);
    if (it == parent_of.end()) return std::nullopt;
    acc = compose(it->second, acc);
    at = it->second.parent;
  }
  return std::nullopt;
}

Expected<StereoRig> rig_from_camera_info(const CameraInfoMsg& left, const CameraInfoMsg& right,
                                         const std::string& where) {
  for (const auto* c : {&left, &right}) {
    const char* side = c == &left ? "left" : "right";
    if (has_distortion(c->D) && !is_identity(c->R)) {
      return Status::error(where + ": the " + std::string(side) +
                           " CameraInfo is not of rectified images (distortion D and a "
                           "rectification R other than the identity): record the image_rect "
                           "topics with a CameraInfo of the rectified camera (D all 0, R identity)");
    }
    if (c->width <= 0 || c->height <= 0 || c->P[0] <= 0 || c->P[5] <= 0) {
      return Status::error(where + ": the " + std::string(side) + " CameraInfo has size " +
                           std::to_string(c->width) + "x" + std::to_string(c->height) +
                           " and P fx, fy = " + std::to_string(c->P[0]) + ", " +
                           std::to_string(c->P[5]) + ": needs a size and fx, fy > 0");
    }
  }
  if (left.width != right.width || left.height != right.height) {
    return Status::error(where + ": the CameraInfo sizes differ (" + std::to_string(left.width) +
                         "x" + std::to_string(left.height) + " and " +
                         std::to_string(right.width) + "x" + std::to_string(right.height) +
                         "): both cameras must have the same image size");
  }
  for (int i : {0, 2, 5, 6}) {
    if (std::abs(left.P[i] - right.P[i]) > 1e-9 * std::max(1.0, std::abs(left.P[i]))) {
      return Status::error(where + ": the CameraInfo P matrices differ in P[" + std::to_string(i) +
                           "] (" + std::to_string(left.P[i]) + " and " +
                           std::to_string(right.P[i]) + "): not a rectified pair");
    }
  }
  if (left.P[3] != 0.0) {
    return Status::error(where + ": the left CameraInfo has P[3] = " + std::to_string(left.P[3]) +
                         " (the left camera's is 0): are left and right swapped?");
  }
  const double baseline_mm = snap(-right.P[3] / right.P[0] * 1000.0);
  if (!(baseline_mm > 0)) {
    return Status::error(where + ": the right CameraInfo has P[3] = " +
                         std::to_string(right.P[3]) +
                         ": it must be −fx·B with the baseline B > 0 (are left and right swapped?)");
  }
  StereoRig rig;
  rig.intrinsics = {left.P[0], left.P[5], left.P[2], left.P[6], left.width, left.height};
  rig.baseline_mm = baseline_mm;
  return rig;
}

Expected<Mount> mount_from_transform(const TransformMsg& t, const std::string& where) {
  const Matrix3 r = matrix_of(t.rotation_xyzw);
  // The optical axes in the base frame: the columns of r.
  const Vector3 right{r[0], r[3], r[6]}, down{r[1], r[4], r[7]}, forward{r[2], r[5], r[8]};
  const double roll_deg = rad_to_deg(std::atan2(right[2], -down[2]));
  if (std::abs(roll_deg) > 0.5) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.2f", roll_deg);
    return Status::error(where + ": " + t.parent + " → " + t.child + " rolls the camera " + buf +
                         "° about its optical axis: stereomap's mount has a yaw and a tilt only "
                         "(REP-103 optical frame: z forward, x right, y down)");
  }
  double yaw_deg = snap(rad_to_deg(std::atan2(forward[1], forward[0])));
  if (yaw_deg < 0) yaw_deg += 360.0;  // calib.yaml's convention: 0 forward, 90 left, 270 right
  const double tilt_deg = snap(rad_to_deg(std::asin(std::clamp(forward[2], -1.0, 1.0))));
  Mount m;
  // As calib.yaml's reader converts degrees, so that equal degrees give equal radians.
  m.yaw_rad = yaw_deg * (kPi / 180);
  m.tilt_rad = tilt_deg * (kPi / 180);
  m.offset_x_mm = snap(t.translation_m[0] * 1000.0);
  m.offset_y_mm = snap(t.translation_m[1] * 1000.0);
  m.height_mm = snap(t.translation_m[2] * 1000.0);
  return m;
}

TransformMsg transform_of_mount(const Mount& mount, const std::string& base_frame,
                                const std::string& optical_frame) {
  const double cy = std::cos(mount.yaw_rad), sy = std::sin(mount.yaw_rad);
  const double ct = std::cos(mount.tilt_rad), st = std::sin(mount.tilt_rad);
  // Columns: the optical x (right), y (down) and z (forward) axes in the base frame. Forward is
  // the yaw's direction raised by the tilt; right is horizontal; down = forward × right.
  const Vector3 forward{ct * cy, ct * sy, st};
  const Vector3 right{sy, -cy, 0.0};
  const Vector3 down{forward[1] * right[2] - forward[2] * right[1],
                     forward[2] * right[0] - forward[0] * right[2],
                     forward[0] * right[1] - forward[1] * right[0]};
  const Matrix3 r{right[0], down[0], forward[0], right[1], down[1], forward[1],
                  right[2], down[2], forward[2]};
  TransformMsg t;
  t.parent = base_frame;
  t.child = optical_frame;
  t.translation_m = {mount.offset_x_mm / 1000.0, mount.offset_y_mm / 1000.0, mount.height_mm / 1000.0};
  t.rotation_xyzw = quaternion_of(r);
  return t;
}

Expected<pipeline::OpenedInput> open_bag_input(const fs::path& path, const BagTopicOptions& t,
                                               const pipeline::PipelineConfig& config) {
  STEREOMAP_RETURN_IF_ERROR(check_regular_file(path));
  if (config.matcher.kind == stereo::MatcherKind::kGroundTruth) {
    return Status::error(path.string() + ": a bag has no true disparity; --matcher ground-truth "
                         "needs a simulated data set with gt/disparity");
  }
  auto bag = BagReader::open(path.string());
  if (!bag) return bag.status();
  const std::string where = path.string();

  std::vector<std::string> missing;
  for (const std::string* topic : {&t.left_image, &t.right_image}) {
    if (messages_on(*bag, *topic) == 0) missing.push_back(*topic);
  }
  if (!missing.empty()) {
    std::string list;
    for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
    return Status::error(where + ": no image messages on " + list + " (expected " + t.left_image +
                         " and " + t.right_image + ", sensor_msgs/Image or CompressedImage; "
                         "found: " + topics_found(*bag) + "); see --left-topic, --right-topic");
  }
  std::optional<CameraInfoMsg> info[2];
  const std::string* info_topics[2] = {&t.left_info, &t.right_info};
  for (int i = 0; i < 2; ++i) {
    auto c = bag->first_camera_info(*info_topics[i]);
    if (!c) return c.status();
    if (!*c) {
      return Status::error(where + ": no sensor_msgs/CameraInfo on " + *info_topics[i] +
                           ": the rig (fx, cx, cy, baseline) comes from it (found: " +
                           topics_found(*bag) + "); see --left-info-topic, --right-info-topic");
    }
    info[i] = **c;
  }
  auto rig = rig_from_camera_info(*info[0], *info[1], where);
  if (!rig) return rig.status();

  std::string odom_source;
  auto odometry = odometry_of(*bag, t, odom_source);
  if (!odometry) return odometry.status();
  if (odometry->empty()) {
    return Status::error(where + ": no odometry: no nav_msgs/Odometry on " + t.odom + " and no " +
                         t.odom_frame + " → " + t.base_frame + " transform on " + t.tf +
                         " (found: " + topics_found(*bag) + "); see --odom-topic");
  }

  pipeline::OpenedInput in;
  Mount mount;
  bool mounted = false;
  if (messages_on(*bag, t.tf_static) > 0 && !info[0]->frame_id.empty()) {
    auto tf = bag->transforms(t.tf_static);
    if (!tf) return tf.status();
    if (auto c = transform_chain(*tf, t.base_frame, info[0]->frame_id)) {
      auto m = mount_from_transform(*c, where + ": " + t.tf_static);
      if (!m) return m.status();
      mount = *m;
      mounted = true;
    }
  }
  if (!mounted) {
    in.notes.push_back(where + ": no " + t.base_frame + " → '" + info[0]->frame_id +
                       "' (the left CameraInfo's frame) on " + t.tf_static +
                       ": the camera's mount comes from the config's mount: section only");
  }

  const long lefts = messages_on(*bag, t.left_image), rights = messages_on(*bag, t.right_image);
  double rate = 0.0;
  for (const BagTopic& topic : bag->topics()) {
    if (topic.name == t.left_image && topic.messages > 1 && topic.end_ns > topic.begin_ns) {
      rate = static_cast<double>(topic.messages - 1) /
             (static_cast<double>(topic.end_ns - topic.begin_ns) * 1e-9);
    }
  }
  STEREOMAP_RETURN_IF_ERROR(bag->start_images(t.left_image, t.right_image));
  in.rig = *rig;
  in.mount = pipeline::effective_mount(config, mount);
  in.source = std::make_unique<BagSource>(std::move(*bag), t, PoseTrack(*odometry),
                                          rig->intrinsics.width, rig->intrinsics.height,
                                          std::min(lefts, rights), rate);
  in.kind = "bag";
  in.name = path.string();
  return in;
}

}  // namespace stereomap::ros
