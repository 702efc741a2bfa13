#include "tcal/parameter_block.hpp"

namespace tcal {

std::vector<const Parameter*> ParameterSet::fitted() const {
  std::vector<const Parameter*> f;
  for (const auto& p : parameters)
    if (p.fitted) f.push_back(&p);
  return f;
}

std::vector<std::string> ParameterSet::fitted_names() const {
  std::vector<std::string> n;
  for (const Parameter* p : fitted()) n.push_back(p->name);
  return n;
}

std::optional<int> ParameterSet::index(const std::string& name) const {
  int k = 0;
  for (const auto& p : parameters) {
    if (!p.fitted) continue;
    if (p.name == name) return k;
    ++k;
  }
  return std::nullopt;
}

const Parameter* ParameterSet::find(const std::string& name) const {
  for (const auto& p : parameters)
    if (p.name == name) return &p;
  return nullptr;
}

Eigen::MatrixXd ParameterSet::covariance_of(const std::vector<std::string>& names) const {
  const int n = static_cast<int>(names.size());
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(n, n);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) {
      const auto ia = index(names[a]), ib = index(names[b]);
      if (ia && ib && *ia < covariance.rows() && *ib < covariance.cols())
        c(a, b) = covariance(*ia, *ib);
    }
  return c;
}

Eigen::MatrixXd ParameterSet::correlation() const {
  Eigen::MatrixXd r = covariance;
  const Eigen::VectorXd sd = covariance.diagonal().cwiseMax(0).cwiseSqrt();
  for (int a = 0; a < r.rows(); ++a)
    for (int b = 0; b < r.cols(); ++b)
      r(a, b) = (sd[a] > 0 && sd[b] > 0) ? covariance(a, b) / (sd[a] * sd[b]) : 0.0;
  return r;
}

}  // namespace tcal
