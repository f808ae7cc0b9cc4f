#include "linalg.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rik
{
  namespace
  {
    constexpr int kMaxSweeps = 60;
    // Rows count as orthogonal once |b_i . b_j| <= 1e-14 ||b_i|| ||b_j||: what is left
    // changes the singular values by ~1e-28 relative and U by ~1e-14 / (relative gap),
    // and it spares the sweep that would only polish rounding noise.
    constexpr double kOrthogonal = 1e-14;
  } // namespace

  void WideSvd::resize(Index m, Index n)
  {
    if (m < 1 || m > kMaxTask)
      throw std::invalid_argument("WideSvd needs 1 <= m <= 6 rows");
    m_ = m;
    n_ = n;
    B_.resize(m, n);
    G_.resize(m, m);
    norms_.resize(m);
    order_.resize(m);
    d_.resize(std::min(m, n));
    U_.resize(m, std::min(m, n));
  }

  void WideSvd::compute(const Matrix & J)
  {
    B_ = J;
    G_.setIdentity();
    for (Index i = 0; i < m_; ++i)
      norms_[i] = B_.row(i).squaredNorm();
    sweeps_ = 0;
    bool rotated = true;
    while (rotated && sweeps_ < kMaxSweeps)
    {
      rotated = false;
      ++sweeps_;
      for (Index i = 0; i + 1 < m_; ++i)
        for (Index j = i + 1; j < m_; ++j)
        {
          const double alpha = norms_[i], beta = norms_[j];
          const double gamma = B_.row(i).dot(B_.row(j));
          if (!(std::abs(gamma) > kOrthogonal * std::sqrt(alpha * beta)))
            continue; // already orthogonal (or a zero row)
          rotated = true;
          const double zeta = (beta - alpha) / (2.0 * gamma);
          const double t = std::copysign(1.0, zeta) / (std::abs(zeta) + std::sqrt(1.0 + zeta * zeta));
          const double c = 1.0 / std::sqrt(1.0 + t * t), s = c * t;
          for (Index k = 0; k < n_; ++k)
          {
            const double bi = B_(i, k), bj = B_(j, k);
            B_(i, k) = c * bi - s * bj;
            B_(j, k) = s * bi + c * bj;
          }
          for (Index k = 0; k < m_; ++k)
          {
            const double gi = G_(k, i), gj = G_(k, j);
            G_(k, i) = c * gi - s * gj;
            G_(k, j) = s * gi + c * gj;
          }
          norms_[i] = B_.row(i).squaredNorm();
          norms_[j] = B_.row(j).squaredNorm();
        }
    }
    for (Index i = 0; i < m_; ++i)
      order_[i] = i;
    std::sort(order_.data(), order_.data() + m_, [&](Index a, Index b) { return norms_[a] > norms_[b]; });
    for (Index l = 0; l < d_.size(); ++l)
    {
      d_[l] = std::sqrt(norms_[order_[l]]);
      U_.col(l) = G_.col(order_[l]);
    }
  }

  void WideSvd::pseudo_inverse(double rcond, double damping, Matrix & out) const
  {
    // J# = sum_l v_l u_l^T d_l / (d_l^2 + damping^2) = sum_l b_l^T u_l^T / (d_l^2 + damping^2)
    // over d_l > rcond d_max
    out.setZero(n_, m_);
    const double cutoff = d_.size() > 0 ? rcond * d_[0] : 0.0;
    for (Index l = 0; l < d_.size(); ++l)
    {
      if (!(d_[l] > cutoff))
        continue;
      const double scale = 1.0 / (d_[l] * d_[l] + damping * damping);
      const Index row = order_[l];
      for (Index c = 0; c < m_; ++c)
      {
        const double u = scale * U_(c, l);
        for (Index k = 0; k < n_; ++k)
          out(k, c) += B_(row, k) * u;
      }
    }
  }
} // namespace rik
