#include "grainflow/solver/dem/domain_cuts.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace grainflow::dem {
namespace {

void check_options(const TankConfig& tank, const DomainCutOptions& opt) {
  auto fits = [&](int boxes, double extent, const char* axis) {
    if (boxes < 1) throw std::invalid_argument(std::string("domain cuts: ") + axis + " boxes must be >= 1");
    if (boxes > 1 && boxes * opt.min_width > extent)  // one box is the whole extent, however narrow
      throw std::invalid_argument(std::string("domain cuts: ") + std::to_string(boxes) + " boxes along " +
                                  axis + " of at least " + std::to_string(opt.min_width) +
                                  " m do not fit in " + std::to_string(extent) + " m");
  };
  fits(opt.px, tank.length, "x");
  fits(opt.py, tank.width, "y");
  if (opt.min_width < 0.0 || opt.snap < 0.0)
    throw std::invalid_argument("domain cuts: min_width and snap must be >= 0");
}

// The interior planes moved to multiples of snap (nearest) and then apart by at least min_width, within
// [0, extent]: a forward sweep pushes each plane up from its lower neighbour, a backward sweep down from its
// upper one (the backward sweep wins where both bind: the boxes then all have min_width at the top end).
void constrain(std::vector<double>& planes, double extent, double min_width, double snap) {
  const std::size_t n = planes.size() - 1;
  planes.front() = 0.0;
  planes.back() = extent;
  double step = min_width;
  if (snap > 0.0) {
    for (std::size_t k = 1; k < n; ++k) planes[k] = std::round(planes[k] / snap) * snap;
    step = std::ceil(min_width / snap - 1e-9) * snap;  // a whole number of snaps
  }
  for (std::size_t k = 1; k < n; ++k) planes[k] = std::max(planes[k], planes[k - 1] + step);
  for (std::size_t k = n - 1; k >= 1; --k) planes[k] = std::min(planes[k], planes[k + 1] - step);
  for (std::size_t k = 1; k < n; ++k) planes[k] = std::max(planes[k], planes[k - 1]);  // extent < n step
}

// Planes at the weighted quantiles k W / boxes of coordinate c (k = 1 .. boxes - 1): midway between the
// grain where the running sum reaches the quantile and the next one.
std::vector<double> quantile_planes(const ParticleStore& p, const std::vector<double>& c,
                                    const std::vector<double>& work, int boxes, double extent) {
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return c[a] != c[b] ? c[a] < c[b] : p.id[a] < p.id[b]; });
  const double total = std::accumulate(work.begin(), work.end(), 0.0);
  std::vector<double> planes(static_cast<std::size_t>(boxes) + 1, 0.0);
  planes.back() = extent;
  double sum = 0.0;
  std::size_t next = 0;
  for (int k = 1; k < boxes; ++k) {
    const double target = total * k / boxes;
    while (next < order.size() && sum + work[order[next]] <= target) sum += work[order[next++]];
    // Grains [0, next) sum to at most the target: the plane goes between grain next - 1 and grain next.
    const double lo = next == 0 ? 0.0 : c[order[next - 1]];
    const double hi = next < order.size() ? c[order[next]] : extent;
    planes[static_cast<std::size_t>(k)] = 0.5 * (lo + hi);
  }
  return planes;
}

// Planes at the quantiles k W / boxes of a histogram of bins of width `bin`: within the bin where the running
// sum reaches the target, at the fraction of the bin's work that reaches it.
std::vector<double> histogram_planes(const std::vector<double>& bins, double bin, int boxes, double extent) {
  const double total = std::accumulate(bins.begin(), bins.end(), 0.0);
  std::vector<double> planes(static_cast<std::size_t>(boxes) + 1, 0.0);
  planes.back() = extent;
  double sum = 0.0;
  std::size_t b = 0;
  for (int k = 1; k < boxes; ++k) {
    const double target = total * k / boxes;
    while (b < bins.size() && sum + bins[b] < target) sum += bins[b++];
    double plane = extent;
    if (b < bins.size())
      plane = (static_cast<double>(b) + (bins[b] > 0.0 ? (target - sum) / bins[b] : 0.0)) * bin;
    planes[static_cast<std::size_t>(k)] = std::min(plane, extent);
  }
  return planes;
}

std::size_t bin_of(double v, double bin, std::size_t bins) {
  const double k = std::floor(v / bin);
  if (!(k > 0.0)) return 0;  // below the origin, or NaN
  return std::min(static_cast<std::size_t>(k), bins - 1);
}

int slab_of(const std::vector<double>& planes, double v) {
  const auto it = std::upper_bound(planes.begin() + 1, planes.end() - 1, v);
  return static_cast<int>(it - (planes.begin() + 1));
}

}  // namespace

int DomainCuts::box_of(double xp, double yp) const {
  const int ix = slab_of(x, xp);
  return ix + px() * slab_of(y_of_slab(ix), yp);
}

DomainCuts equal_cuts(const TankConfig& tank, const DomainCutOptions& opt) {
  check_options(tank, opt);
  DomainCuts cuts;
  for (int k = 0; k <= opt.px; ++k) cuts.x.push_back(tank.length * k / opt.px);
  for (int k = 0; k <= opt.py; ++k) cuts.y.push_back(tank.width * k / opt.py);
  constrain(cuts.x, tank.length, opt.min_width, opt.snap);
  constrain(cuts.y, tank.width, opt.min_width, opt.snap);
  return cuts;
}

std::vector<double> grain_work(const NeighborList& nl, std::size_t grains) {
  std::vector<double> w(grains, 1.0);
  if (nl.rows() == grains)
    for (std::size_t i = 0; i < grains; ++i) w[i] += nl.end(i) - nl.begin(i);
  return w;
}

DomainCuts balanced_cuts(const ParticleStore& p, const std::vector<double>& work, const TankConfig& tank,
                         const DomainCutOptions& opt) {
  check_options(tank, opt);
  if (work.size() != p.size()) throw std::invalid_argument("domain cuts: one work value per grain expected");
  DomainCuts cuts;
  cuts.x = quantile_planes(p, p.x, work, opt.px, tank.length);
  cuts.y = quantile_planes(p, p.y, work, opt.py, tank.width);
  constrain(cuts.x, tank.length, opt.min_width, opt.snap);
  constrain(cuts.y, tank.width, opt.min_width, opt.snap);
  return cuts;
}

WorkHistograms work_histograms(const TankConfig& tank, double bin_width) {
  if (!(bin_width > 0.0)) throw std::invalid_argument("domain cuts: the histogram bin width must be > 0 m");
  constexpr double kMaxBins = 65536.0;
  WorkHistograms h;
  const double nx = std::clamp(std::ceil(tank.length / bin_width), 1.0, kMaxBins);
  const double ny = std::clamp(std::ceil(tank.width / bin_width), 1.0, kMaxBins);
  h.bin_x = tank.length / nx;
  h.bin_y = tank.width / ny;
  h.x.assign(static_cast<std::size_t>(nx), 0.0);
  h.y.assign(static_cast<std::size_t>(ny), 0.0);
  return h;
}

void add_work(WorkHistograms& h, double x, double y, double work) {
  h.x[bin_of(x, h.bin_x, h.x.size())] += work;
  h.y[bin_of(y, h.bin_y, h.y.size())] += work;
}

DomainCuts histogram_cuts(const WorkHistograms& h, const TankConfig& tank, const DomainCutOptions& opt) {
  check_options(tank, opt);
  DomainCuts cuts;
  cuts.x = histogram_planes(h.x, h.bin_x, opt.px, tank.length);
  cuts.y = histogram_planes(h.y, h.bin_y, opt.py, tank.width);
  constrain(cuts.x, tank.length, opt.min_width, opt.snap);
  constrain(cuts.y, tank.width, opt.min_width, opt.snap);
  return cuts;
}

DomainCuts per_slab_cuts(DomainCuts brick, const std::vector<std::vector<double>>& slab_bins, double bin_y,
                         const TankConfig& tank, const DomainCutOptions& opt) {
  check_options(tank, opt);
  if (brick.px() < 2 || brick.py() < 2) return brick;
  if (static_cast<int>(slab_bins.size()) != brick.px())
    throw std::invalid_argument("domain cuts: one y histogram per x slab expected");
  brick.slab_y.resize(slab_bins.size());
  for (std::size_t ix = 0; ix < slab_bins.size(); ++ix) {
    std::vector<double>& planes = brick.slab_y[ix];
    planes = histogram_planes(slab_bins[ix], bin_y, opt.py, tank.width);
    constrain(planes, tank.width, opt.min_width, opt.snap);
  }
  return brick;
}

void add_slab_work(std::vector<std::vector<double>>& slab_bins, const DomainCuts& cuts,
                   const WorkHistograms& h, double x, double y, double work) {
  slab_bins[static_cast<std::size_t>(slab_of(cuts.x, x))][bin_of(y, h.bin_y, h.y.size())] += work;
}

std::vector<double> box_work(const DomainCuts& cuts, const ParticleStore& p,
                             const std::vector<double>& work) {
  std::vector<double> out(static_cast<std::size_t>(cuts.px() * cuts.py()), 0.0);
  for (std::size_t i = 0; i < p.size(); ++i)
    out[static_cast<std::size_t>(cuts.box_of(p.x[i], p.y[i]))] += work[i];
  return out;
}

double imbalance(const std::vector<double>& box_work) {
  if (box_work.empty()) return 1.0;
  const double total = std::accumulate(box_work.begin(), box_work.end(), 0.0);
  if (total <= 0.0) return 1.0;
  return *std::max_element(box_work.begin(), box_work.end()) * static_cast<double>(box_work.size()) / total;
}

}  // namespace grainflow::dem
