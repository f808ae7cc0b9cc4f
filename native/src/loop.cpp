#include "loop.hpp"

#include <pinocchio/spatial.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rik
{
  namespace
  {
    /// Index of the interval of `knots` (increasing) holding s: searchsorted(right) - 1,
    /// clipped into [0, intervals - 1].
    Index interval(const std::vector<double> & knots, double s, Index intervals)
    {
      const Index k = std::upper_bound(knots.begin(), knots.end(), s) - knots.begin() - 1;
      return std::min(std::max<Index>(k, 0), intervals - 1);
    }

    double clip_s(double s, double s_max)
    {
      return std::min(std::max(s, 0.0), s_max);
    }
  } // namespace

  Loop Loop::polygon(const Matrix & vertices)
  {
    const Index K = vertices.rows(), d = vertices.cols();
    if (K < 2 || d < 2)
      throw std::invalid_argument("a polygon loop needs at least two vertices of 2 or more coordinates");
    if (!vertices.allFinite())
      throw std::invalid_argument("polygon vertices must be finite numbers");
    Loop loop;
    loop.kind_ = Kind::POLYGON;
    loop.position_dim_ = static_cast<int>(d);
    loop.closed_.resize(K + 1, d);
    loop.closed_.topRows(K) = vertices;
    loop.closed_.row(K) = vertices.row(0);
    loop.edges_ = loop.closed_.bottomRows(K) - loop.closed_.topRows(K);
    loop.cumulative_.assign(1, 0.0);
    for (Index k = 0; k < K; ++k)
    {
      const double length = loop.edges_.row(k).norm();
      if (!(length > 1e-12))
        throw std::invalid_argument("a polygon loop has two equal consecutive vertices");
      loop.lengths_.push_back(length);
      loop.cumulative_.push_back(loop.cumulative_.back() + length);
    }
    loop.s_max_ = loop.cumulative_.back();
    return loop;
  }

  Loop Loop::circle(const Vector & center, double radius, const Vector & u, const Vector & v)
  {
    if (!(std::isfinite(radius) && radius > 0))
      throw std::invalid_argument("circle radius must be positive");
    if (center.size() < 2 || u.size() != center.size() || v.size() != center.size())
      throw std::invalid_argument("circle center, u and v must be vectors of the same dimension");
    Loop loop;
    loop.kind_ = Kind::CIRCLE;
    loop.position_dim_ = static_cast<int>(center.size());
    loop.center_ = center;
    loop.u_ = u;
    loop.v_ = v;
    loop.radius_ = radius;
    const double uu = u.squaredNorm(), vv = v.squaredNorm(), uv = u.dot(v);
    const double largest = 0.5 * (uu + vv) + std::sqrt(0.25 * (uu - vv) * (uu - vv) + uv * uv);
    loop.curvature_ = std::sqrt(largest) / radius;
    loop.s_max_ = 2 * M_PI * radius;
    return loop;
  }

  Loop Loop::pose(const Loop & position, const Vector & keyframe_s, const Matrix & keyframe_rotations)
  {
    if (position.is_pose() || position.dim() != 3)
      throw std::invalid_argument("a pose loop needs a 3-D position loop");
    const Index K = keyframe_s.size();
    if (K == 0 || keyframe_rotations.rows() != K || keyframe_rotations.cols() != 9 || keyframe_s[0] != 0.0)
      throw std::invalid_argument("pose keyframes need one rotation (9 values) per s, the first at s = 0");
    for (Index k = 1; k < K; ++k)
      if (!(keyframe_s[k] > keyframe_s[k - 1]))
        throw std::invalid_argument("pose keyframe s must increase strictly");
    if (!(keyframe_s[K - 1] < position.s_max()))
      throw std::invalid_argument("pose keyframe s must stay below s_max");
    auto keys = std::make_shared<Keyframes>();
    for (Index k = 0; k < K; ++k)
    {
      keys->s.push_back(keyframe_s[k]);
      Eigen::Matrix3d R;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          R(r, c) = keyframe_rotations(k, 3 * r + c);
      keys->rotation.push_back(R);
    }
    keys->s.push_back(position.s_max());
    keys->rotation.push_back(keys->rotation.front());
    for (Index k = 0; k < K; ++k)
    {
      const Eigen::Matrix3d relative = keys->rotation[k].transpose() * keys->rotation[k + 1];
      keys->log.push_back(pinocchio::log3(relative));
    }
    Loop loop = position;
    for (Index k = 0; k < K; ++k)
      loop.angular_rate_ = std::max(loop.angular_rate_, keys->log[k].norm() / (keys->s[k + 1] - keys->s[k]));
    loop.pose_ = std::move(keys);
    return loop;
  }

  void Loop::position_point(double s, Target & out) const
  {
    const Index d = position_dim_;
    if (kind_ == Kind::POLYGON)
    {
      s = clip_s(s, s_max_);
      if (s >= s_max_)
      {
        out.head(d) = closed_.row(0).transpose();
        return;
      }
      const Index k = interval(cumulative_, s, static_cast<Index>(lengths_.size()));
      const double t = (s - cumulative_[k]) / lengths_[k];
      for (Index i = 0; i < d; ++i)
        out[i] = closed_(k, i) + t * edges_(k, i);
      return;
    }
    const double theta = s >= s_max_ ? 0.0 : s / radius_;
    const double c = std::cos(theta), sn = std::sin(theta);
    for (Index i = 0; i < d; ++i)
      out[i] = center_[i] + radius_ * (c * u_[i] + sn * v_[i]);
  }

  void Loop::corners(double s_a, double s_b, std::vector<double> & out) const
  {
    if (kind_ == Kind::POLYGON)
      for (std::size_t k = 1; k + 1 < cumulative_.size(); ++k)
        if (cumulative_[k] > s_a && cumulative_[k] < s_b)
          out.push_back(cumulative_[k]);
    if (pose_)
      for (std::size_t k = 1; k + 1 < pose_->s.size(); ++k)
        if (pose_->s[k] > s_a && pose_->s[k] < s_b)
          out.push_back(pose_->s[k]);
  }

  void Loop::rotation(double s, Eigen::Matrix3d & out) const
  {
    const Keyframes & keys = *pose_;
    s = clip_s(s, s_max_);
    if (s >= s_max_)
    {
      out = keys.rotation.front();
      return;
    }
    const Index k = interval(keys.s, s, static_cast<Index>(keys.log.size()));
    const double t = (s - keys.s[k]) / (keys.s[k + 1] - keys.s[k]);
    const Eigen::Vector3d step = t * keys.log[k];
    out = keys.rotation[k] * pinocchio::exp3(step);
  }

  void Loop::point(double s, Target & out) const
  {
    out.resize(dim());
    position_point(s, out);
    if (!pose_)
      return;
    Eigen::Matrix3d R;
    rotation(s, R);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        out[3 + 3 * r + c] = R(r, c);
  }
} // namespace rik
