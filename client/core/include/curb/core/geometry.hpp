// Planar geometry shared by every Curb component: poses, polylines and oriented boxes.
// All lengths in metres, angles in radians, counter-clockwise positive (ROS REP 103).
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace curb {

/// A point or vector in a planar frame, metres.
using Vec2 = Eigen::Vector2d;

/// A planar pose: position of a reference point and heading (yaw) in a named frame.
struct Pose2D {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;  ///< Heading, counter-clockwise from the frame's x axis.
};

/// An ordered list of points (a lane marking, a road edge, a reference line), metres.
using Polyline = std::vector<Vec2>;

/// A rectangle of the given length (along yaw) and width centred on `center`.
struct OrientedBox {
  Vec2 center = Vec2::Zero();
  double yaw_rad = 0.0;
  double length_m = 0.0;
  double width_m = 0.0;

  /// The four corners, counter-clockwise starting front-left.
  std::array<Vec2, 4> Corners() const;
};

/// True when the two boxes overlap with positive area (separating-axis test).
bool BoxesOverlap(const OrientedBox& a, const OrientedBox& b);

/// Wraps an angle to (-pi, pi].
double WrapAngle(double angle_rad);

/// Unit conversion constants for the imperial units of NGSIM.
inline constexpr double kMetresPerFoot = 0.3048;

}  // namespace curb
