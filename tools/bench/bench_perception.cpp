// Visual front-end cost per keyframe at 320 x 240 on a generated home: stereo render, ORB
// (view score), stereo points, loop-closure verification against the previous keyframe (0.3 m /
// 10 degrees away, the keyframe spacing), with heap allocations counted per stage. Also prints the
// view score per texture class and loop-closure accuracy figures. Never asserts on time.
#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <vector>

#include "algos/perception/feature_store.hpp"
#include "algos/perception/keyframe_perception.hpp"
#include "algos/perception/loop_closure.hpp"
#include "engine/allocation_counter.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/stereo_renderer.hpp"
#include "tools/bench/support.hpp"
#include "tools/common/process_memory.hpp"

using namespace sae;

namespace {

// The simulator's default camera: 320 x 240 px, 70 degrees, 6 cm baseline.
hal::StereoCameraInfo default_camera() { return sim::stereo_camera_info(sim::StereoSimOptions{}); }

}  // namespace

int main() {
  const hal::StereoCameraInfo camera = default_camera();
  sim::World home;
  if (Status s = sim::generate_home(1, {}, home); !s) {
    std::printf("generate_home failed: %s\n", s.message().c_str());
    return 1;
  }
  home.compute_clearance();
  sim::StereoRenderer renderer;
  if (Status s = renderer.init(home, camera, {}, 1); !s) {
    std::printf("renderer init failed: %s\n", s.message().c_str());
    return 1;
  }
  algos::KeyframePerception perception;
  algos::LoopClosureVerifier verifier;
  if (!perception.configure({}, camera) || !verifier.configure({}, 500)) return 1;
  algos::KeyframeFeatures previous, current;
  previous.reserve(500);
  current.reserve(500);
  hal::StereoFrame frame;
  frame.allocate(camera.intrinsics);
  std::printf("world %s: %d x %d cells, %zu furniture blobs, renderer bytes_required %zu\n",
              home.name.c_str(), home.width, home.height, renderer.furniture_blobs(),
              sim::StereoRenderer::bytes_required(home, camera, {}));

  // Keyframe pairs at random free places with 0.4 m clearance.
  Random random(5);
  const int keyframes = 300;
  std::vector<double> render_ms, features_ms, verify_ms, total_ms, scores, inliers;
  std::uint64_t render_allocations = 0, features_allocations = 0, verify_allocations = 0;
  int accepted = 0, attempted = 0;
  std::vector<double> errors_m, errors_deg, nees;
  int outcomes[5] = {};
  for (int k = 0; k < keyframes;) {
    const Point2 p{random.uniform(home.origin.x, home.origin.x + home.width * home.resolution_m),
                   random.uniform(home.origin.y, home.origin.y + home.height * home.resolution_m)};
    if (home.occupied_at(p) || home.clearance_at(p) < 0.4) continue;
    const Pose2 pose_a{p.x, p.y, random.uniform(-kPi, kPi)};
    const Pose2 pose_b =
        pose_a.compose({0.3 * std::cos(0.5), 0.3 * std::sin(0.5), 10.0 * kPi / 180.0});
    if (home.occupied_at(pose_b.position())) continue;
    ++k;
    renderer.render(pose_a, 1.0, frame);
    perception.process(frame, previous);
    double t0 = bench::host_time_ms();
    std::uint64_t a0 = engine::allocation_counts().allocations;
    renderer.render(pose_b, 1.0, frame);
    const double t1 = bench::host_time_ms();
    const std::uint64_t a1 = engine::allocation_counts().allocations;
    perception.process(frame, current);
    const double t2 = bench::host_time_ms();
    const std::uint64_t a2 = engine::allocation_counts().allocations;
    const algos::LoopClosureResult result = verifier.verify(previous, current);
    const double t3 = bench::host_time_ms();
    const std::uint64_t a3 = engine::allocation_counts().allocations;
    render_ms.push_back(t1 - t0);
    features_ms.push_back(t2 - t1);
    verify_ms.push_back(t3 - t2);
    total_ms.push_back(t3 - t0);
    render_allocations += a1 - a0;
    features_allocations += a2 - a1;
    verify_allocations += a3 - a2;
    scores.push_back(static_cast<double>(current.view_score()));
    ++attempted;
    ++outcomes[static_cast<int>(result.outcome)];
    if (result.accepted()) {
      ++accepted;
      inliers.push_back(static_cast<double>(result.inliers));
      const Pose2 truth = pose_a.between(pose_b);
      errors_m.push_back(std::hypot(result.relative.x - truth.x, result.relative.y - truth.y));
      errors_deg.push_back(std::abs(wrap_angle(result.relative.yaw - truth.yaw)) * 180.0 / kPi);
      // Normalised estimation error squared: ~3 on average when the covariance is honest.
      Eigen::Matrix3d covariance;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) covariance(r, c) = result.covariance[r][c];
      const Eigen::Vector3d e(result.relative.x - truth.x, result.relative.y - truth.y,
                              wrap_angle(result.relative.yaw - truth.yaw));
      nees.push_back(e.dot(covariance.ldlt().solve(e)));
    }
  }
  bench::print_row("render stereo pair 320x240 (4 rays/column)", bench::summarize(render_ms), "ms");
  bench::print_row("ORB + stereo points", bench::summarize(features_ms), "ms");
  bench::print_row("loop-closure verification", bench::summarize(verify_ms), "ms");
  bench::print_row("keyframe total (render + ORB + stereo + verify)", bench::summarize(total_ms),
                   "ms");
  bench::print_row(
      "perception only (ORB + stereo + verify)",
      [&] {
        std::vector<double> v;
        for (std::size_t i = 0; i < features_ms.size(); ++i)
          v.push_back(features_ms[i] + verify_ms[i]);
        return bench::summarize(v);
      }(),
      "ms");
  bench::print_row("view score (home, random poses)", bench::summarize(scores), "features");
  std::printf(
      "allocations per keyframe: render %.1f, ORB + stereo %.1f, verify %.1f (counting %s)\n",
      static_cast<double>(render_allocations) / keyframes,
      static_cast<double>(features_allocations) / keyframes,
      static_cast<double>(verify_allocations) / keyframes,
      engine::allocation_counting_enabled() ? "on" : "off");
  std::printf("loop closure, pairs 0.3 m / 10 deg apart at random poses: %d of %d accepted\n",
              accepted, attempted);
  for (int o = 0; o < 5; ++o)
    std::printf("  %s: %d\n", algos::to_string(static_cast<algos::LoopClosureOutcome>(o)),
                outcomes[o]);
  if (accepted > 0) {
    bench::print_row("  inliers of accepted", bench::summarize(inliers), "");
    bench::print_row("  translation error of accepted", bench::summarize(errors_m), "m");
    bench::print_row("  rotation error of accepted", bench::summarize(errors_deg), "deg");
    bench::print_row("  NEES of accepted (3 dof: mean 3 if honest)", bench::summarize(nees), "");
  }

  // View score per texture class: a 10 m x 10 m room, 12 poses 1-4 m from a wall.
  const sim::World room = sim::make_rectangle_room(10.0, 10.0, 0.05, 0.1);
  const sim::TextureAssignment classes[3] = {sim::TextureAssignment::all_rich,
                                             sim::TextureAssignment::all_medium,
                                             sim::TextureAssignment::all_bare};
  const char* names[3] = {"rich", "medium", "bare"};
  for (int c = 0; c < 3; ++c) {
    sim::StereoRendererOptions options;
    options.texture_assignment = classes[c];
    sim::StereoRenderer class_renderer;
    if (!class_renderer.init(room, camera, options, 2)) return 1;
    std::vector<double> class_scores, class_points;
    Random poses(9);
    for (int i = 0; i < 12; ++i) {
      const double distance = poses.uniform(1.0, 4.0);
      const Pose2 pose{10.0 - distance, poses.uniform(3.0, 7.0), poses.uniform(-0.4, 0.4)};
      class_renderer.render(pose, 1.0, frame);
      class_scores.push_back(static_cast<double>(perception.process(frame, current)));
      class_points.push_back(static_cast<double>(current.valid_points()));
    }
    char label[96];
    std::snprintf(label, sizeof label, "view score, %s wall 1-4 m", names[c]);
    bench::print_row(label, bench::summarize(class_scores), "features");
    std::snprintf(label, sizeof label, "stereo points, %s wall 1-4 m", names[c]);
    bench::print_row(label, bench::summarize(class_points), "points");
  }
  std::printf("peak memory: %.1f MiB\n",
              static_cast<double>(tools::peak_memory_bytes()) / (1024.0 * 1024.0));
  return 0;
}
