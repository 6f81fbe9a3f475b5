#include "hitchpilot/path/feasibility.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace hitchpilot {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Per spline piece: enough points to catch the curvature peak of a quintic
// (it has at most a few extrema), never so many that a long path is slow.
constexpr int kMinSamplesPerPiece = 16;
constexpr int kMaxSamplesPerPiece = 64;
constexpr double kSampleSpacingInWheelbases = 0.05;

std::string num(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v;
  return s.str();
}

// Trailer-axle curvature (per metre of the axle's own path) that puts the
// control point, `offset_m` along the axis, on a path of curvature kappa_p.
// Infinite when no circle of the axle does (|kappa_p| >= 1/|offset|).
double axle_curvature(double kappa_p, double offset_m) {
  const double q = offset_m * kappa_p;
  if (std::abs(q) >= 1.0) return std::copysign(kInf, kappa_p);
  return kappa_p / std::sqrt(1.0 - q * q);
}

// Steady-state trailer curvature at articulation phi; infinite once the trailer
// would turn about its own axle (the hitch moving square to the trailer axis).
double trailer_curvature_at(const VehicleGeometry& g, double phi_rad) {
  const double denominator = g.trailer_wheelbase_m * std::cos(phi_rad) + g.hitch_offset_m;
  if (denominator <= 0.0) return kInf;
  return std::sin(phi_rad) / denominator;
}

// The articulation range the vehicle can hold in steady state: within the safe
// range, and where the tractor's equilibrium curvature is within its steering.
// reverse_recoverable_articulation() is exactly the articulation whose
// equilibrium needs full steering (sin phi = kappa_max (L2 + M cos phi)), the
// same in both gears, since phi' = 0 does not depend on the sign of the speed.
// It stops at pi/2, so a given max_articulation beyond 90 deg is not credited
// beyond it: conservative, and no real rig holds that.
double holdable_articulation(const VehicleGeometry& g) {
  return std::min(g.max_articulation(), reverse_recoverable_articulation(g));
}

std::string vehicle_numbers(const VehicleGeometry& g) {
  return "max_steer " + num(g.max_steer_rad) + " rad, L1 " + num(g.tractor_wheelbase_m) + " m, L2 " +
         num(g.trailer_wheelbase_m) + " m, hitch_offset " + num(g.hitch_offset_m) + " m";
}

struct Sample {
  double s_m;
  double path_curvature_per_m;  // the control point's, d(heading)/ds
};

// The worst sample over a limit, and the stretch of samples beyond it.
struct Excess {
  bool found = false;
  double worst_ratio = 0.0;
  Sample worst{};
  double first_s_m = 0.0, last_s_m = 0.0;

  void add(const Sample& x, double axle_abs, double limit) {
    if (!(axle_abs > limit)) return;
    const double ratio = limit > 0.0 ? axle_abs / limit : kInf;
    if (!found) first_s_m = x.s_m;
    last_s_m = x.s_m;
    if (!found || ratio > worst_ratio) worst_ratio = ratio, worst = x;
    found = true;
  }
};

}  // namespace

const char* to_string(FindingSeverity s) { return s == FindingSeverity::kError ? "error" : "warning"; }

bool FeasibilityReport::has_errors() const { return first_error() != nullptr; }

const FeasibilityFinding* FeasibilityReport::first_error() const {
  for (const auto& f : findings)
    if (f.severity == FindingSeverity::kError) return &f;
  return nullptr;
}

FeasibilityOptions feasibility_options(const VehicleGeometry& g, const PredictiveParams& params) {
  const PredictiveParams r = params.resolved(g);
  FeasibilityOptions o;
  o.control_offset_m = r.tracking.control_offset_m;
  o.controller_articulation_limit_rad = r.max_desired_articulation_rad;
  return o;
}

double holdable_trailer_curvature(const VehicleGeometry& g) { return trailer_curvature_at(g, holdable_articulation(g)); }

FeasibilityReport check_feasibility(const Path& path, const VehicleGeometry& g, const FeasibilityOptions& options) {
  FeasibilityReport report;
  const double L2 = g.trailer_wheelbase_m;
  const double d = options.control_offset_m;
  const double phi_hold = holdable_articulation(g);
  const double kappa_hold = trailer_curvature_at(g, phi_hold);
  const double phi_controller =
      std::min(phi_hold, options.controller_articulation_limit_rad
                             ? *options.controller_articulation_limit_rad
                             : *PredictiveParams{}.resolved(g).max_desired_articulation_rad);
  const double kappa_controller = trailer_curvature_at(g, phi_controller);
  const double spacing_m = kSampleSpacingInWheelbases * L2;

  auto offset_note = [&](double kappa_p) {
    if (d == 0.0) return std::string();
    return " (the control point is " + num(std::abs(d)) + " m " + (d > 0.0 ? "ahead of" : "behind") +
           " the trailer axle: the axle needs " + num(std::abs(axle_curvature(kappa_p, d))) + " 1/m)";
  };

  for (std::size_t i = 0; i < path.segment_count(); ++i) {
    const PathSegment& seg = path.segment(i);
    const std::string field = "path[" + std::to_string(i) + "]";
    const auto& knots = seg.knots();
    Excess beyond_vehicle, beyond_controller;
    auto visit = [&](const Sample& x) {
      const double axle_abs = std::abs(axle_curvature(x.path_curvature_per_m, d));
      beyond_vehicle.add(x, axle_abs, kappa_hold);
      beyond_controller.add(x, axle_abs, kappa_controller);
    };
    for (std::size_t p = 0; p < seg.piece_count(); ++p) {
      const double s0 = seg.arc_length(PathCursor{p, 0.0, 0.0});
      const double s1 = seg.arc_length(PathCursor{p, 1.0, 0.0});
      // The spline passes each knot with the knot's curvature exactly; at()
      // at the segment's ends would give the straight extension's 0 instead.
      visit({s0, knots[p].curvature_per_m});
      const double pieces = std::ceil((s1 - s0) / spacing_m);
      const int n = static_cast<int>(
          std::clamp(std::isfinite(pieces) ? pieces : 0.0, double{kMinSamplesPerPiece}, double{kMaxSamplesPerPiece}));
      for (int k = 1; k < n; ++k) {
        const double s = s0 + (s1 - s0) * k / n;
        visit({s, seg.at(s).curvature_per_m});
      }
    }
    visit({seg.length_m(), knots.back().curvature_per_m});

    if (beyond_vehicle.found) {
      const Excess& e = beyond_vehicle;
      const double kappa_p = std::abs(e.worst.path_curvature_per_m);
      FeasibilityFinding f;
      f.severity = FindingSeverity::kError;
      f.kind = FindingKind::kCurvatureBeyondVehicle;
      f.segment = i;
      f.field = field;
      f.s_m = e.worst.s_m;
      f.value = kappa_p;
      f.limit = kappa_hold;
      const bool unreachable_point = d != 0.0 && std::abs(d * kappa_p) >= 1.0;
      f.message = "curvature " + num(kappa_p) + " 1/m at s = " + num(e.worst.s_m) + " m";
      if (e.last_s_m > e.first_s_m)
        f.message += " (beyond the limit from s = " + num(e.first_s_m) + " to " + num(e.last_s_m) + " m)";
      if (unreachable_point)
        f.message += ": the control point, " + num(std::abs(d)) +
                     " m from the trailer axle, cannot run on a circle smaller than " + num(std::abs(d)) + " m";
      else
        f.message += " exceeds the " + num(kappa_hold) + " 1/m the vehicle can hold (" + vehicle_numbers(g) +
                     "; steady state at articulation " + num(phi_hold) + " rad)" + offset_note(kappa_p);
      report.findings.push_back(std::move(f));
    } else if (beyond_controller.found) {
      const Excess& e = beyond_controller;
      const double kappa_p = std::abs(e.worst.path_curvature_per_m);
      FeasibilityFinding f;
      f.severity = FindingSeverity::kWarning;
      f.kind = FindingKind::kCurvatureBeyondController;
      f.segment = i;
      f.field = field;
      f.s_m = e.worst.s_m;
      f.value = kappa_p;
      f.limit = kappa_controller;
      f.message = "curvature " + num(kappa_p) + " 1/m at s = " + num(e.worst.s_m) + " m exceeds the " +
                  num(kappa_controller) + " 1/m the controller holds with its reverse reserve (articulation limit " +
                  num(phi_controller) + " rad, controller.max_desired_articulation)" + offset_note(kappa_p) +
                  ": the trailer cannot stay on the path there (the paper's controller plans the smallest "
                  "deviation, controller.articulation_plan)";
      report.findings.push_back(std::move(f));
    }

    // A cusp: the vehicle stops at the joining knot and changes gear; the
    // articulation it arrives with is the one it leaves with.
    if (i + 1 < path.segment_count() && path.segment(i + 1).direction() != seg.direction()) {
      const PathSegment& next = path.segment(i + 1);
      const double k_end = knots.back().curvature_per_m;
      const double k_start = next.knots().front().curvature_per_m;
      const double a_end = axle_curvature(k_end, d), a_start = axle_curvature(k_start, d);
      // Only finite curvatures have a steady state; the others are errors above.
      if (std::isfinite(a_end) && std::isfinite(a_start)) {
        const double phi_end = steady_state_articulation(g, sign_of(seg.direction()) * a_end);
        const double phi_start = steady_state_articulation(g, sign_of(next.direction()) * a_start);
        const double jump = std::abs(phi_start - phi_end);
        if (jump > options.cusp_articulation_tolerance_rad) {
          FeasibilityFinding f;
          f.severity = FindingSeverity::kError;
          f.kind = FindingKind::kCuspArticulationJump;
          f.segment = i + 1;
          f.field = "path[" + std::to_string(i + 1) + "].knots[0]";
          f.s_m = 0.0;
          f.value = jump;
          f.limit = options.cusp_articulation_tolerance_rad;
          f.message = "cusp after " + field + ": the articulation would have to jump from " + num(phi_end) +
                      " rad (curvature " + num(k_end) + " 1/m, " + to_string(seg.direction()) + ") to " +
                      num(phi_start) + " rad (curvature " + num(k_start) + " 1/m, " + to_string(next.direction()) +
                      "), but it cannot change while the vehicle stands (tolerance " +
                      num(options.cusp_articulation_tolerance_rad) +
                      " rad); give both sides curvatures that need the same articulation (retracing a curve "
                      "backward means the opposite sign of curvature)";
          report.findings.push_back(std::move(f));
        }
      }
    }
  }

  // Legs: runs of segments in one gear, between gear changes. (The vehicle
  // also stops at a join in one gear, but drives on as it was: the trailer
  // settles over the whole run.)
  const double settle_m = options.settle_wheelbases * L2;
  for (std::size_t first = 0; first < path.segment_count();) {
    std::size_t last = first;
    double length_m = path.segment(first).length_m();
    while (last + 1 < path.segment_count() && path.segment(last + 1).direction() == path.segment(first).direction())
      length_m += path.segment(++last).length_m();
    if (length_m < settle_m) {
      FeasibilityFinding f;
      f.severity = FindingSeverity::kWarning;
      f.kind = FindingKind::kShortLeg;
      f.segment = first;
      f.field = "path[" + std::to_string(first) + "]";
      f.s_m = 0.0;
      f.value = length_m;
      f.limit = settle_m;
      const std::string leg =
          first == last ? f.field : "path[" + std::to_string(first) + "] to path[" + std::to_string(last) + "]";
      f.message = leg + " (" + to_string(path.segment(first).direction()) + ", between gear changes) is " +
                  num(length_m) + " m long, shorter than the " + num(settle_m) +
                  " m (trailer wheelbase) the trailer needs to settle on the path before the gear changes or the path ends";
      report.findings.push_back(std::move(f));
    }
    first = last + 1;
  }
  // Path order: the leg findings were appended after the per-segment ones.
  std::stable_sort(report.findings.begin(), report.findings.end(),
                   [](const FeasibilityFinding& a, const FeasibilityFinding& b) { return a.segment < b.segment; });
  return report;
}

}  // namespace hitchpilot
