// X-loops x(s) by arc length s in [0, s_max], as rik_pin.loops.{polygon,circle,pose}:
//  * polygon through K vertices, closed, at unit speed; s clipped into [0, s_max] and
//    x(s_max) = x(0) exactly;
//  * circle c + r (cos(s/r) u + sin(s/r) v), theta = 0 at s >= s_max;
//  * pose: a 3-D polygon/circle position loop with orientation keyframes (s_k, R_k),
//    R(s) = R_k exp3(t log3(R_k^T R_k+1)), back to R_0 at s_max; points are 12-vectors
//    (p, R row by row).
#pragma once

#include "common.hpp"

#include <Eigen/Geometry>

#include <memory>
#include <vector>

namespace rik
{
  class Loop
  {
  public:
    enum class Kind
    {
      POLYGON,
      CIRCLE
    };

    /// vertices (K, d), K >= 2, the first is x(0); the polygon closes back to it.
    static Loop polygon(const Matrix & vertices);
    static Loop circle(const Vector & center, double radius, const Vector & u, const Vector & v);
    /// A position loop of dimension 3 with keyframes s (K,) starting at 0 and rotations
    /// (K, 9) row by row.
    static Loop pose(const Loop & position, const Vector & keyframe_s, const Matrix & keyframe_rotations);

    double s_max() const
    {
      return s_max_;
    }
    /// Size of a point: the position dimension, or 12 for a pose loop.
    int dim() const
    {
      return pose_ ? 12 : position_dim_;
    }
    bool is_pose() const
    {
      return static_cast<bool>(pose_);
    }

    /// x(s) into out (resized to dim()).
    void point(double s, Target & out) const;

    /// Upper bound [1/m] on ||x''(s)|| of the position between corners: 0 on a polygon,
    /// sqrt(lambda_max([u v]^T [u v])) / r on a circle (1/r for orthonormal u, v).
    double curvature_bound() const
    {
      return curvature_;
    }
    /// The polygon's vertex parameters s strictly inside (s_a, s_b), appended in order,
    /// then a pose loop's keyframe s inside it (where x is not smooth); none on a circle.
    void corners(double s_a, double s_b, std::vector<double> & out) const;
    /// A pose loop's largest angular rate [rad/m]: max_k |log3(R_k^T R_k+1)| / (s_k+1 - s_k)
    /// (the target turns at a constant world rate between keyframes); 0 otherwise.
    double angular_rate_bound() const
    {
      return angular_rate_;
    }

  private:
    struct Keyframes
    {
      std::vector<double> s;                 // closed: K + 1 values, the last s_max
      std::vector<Eigen::Matrix3d> rotation; // closed: R_0 repeated at the end
      std::vector<Eigen::Vector3d> log;      // K: log3(R_k^T R_k+1)
    };

    Loop() = default;
    void position_point(double s, Target & out) const;
    void rotation(double s, Eigen::Matrix3d & out) const;

    Kind kind_ = Kind::POLYGON;
    int position_dim_ = 0;
    double s_max_ = 0.;
    // polygon
    Matrix closed_; // (K + 1, d)
    Matrix edges_;  // (K, d)
    std::vector<double> lengths_, cumulative_;
    // circle
    Vector center_, u_, v_;
    double radius_ = 0.;
    double curvature_ = 0.;
    double angular_rate_ = 0.;
    // pose
    std::shared_ptr<const Keyframes> pose_;
  };
} // namespace rik
