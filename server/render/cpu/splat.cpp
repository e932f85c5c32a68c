#include "render/cpu/splat.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "render/cpu/huge_pages.hpp"

namespace rmgs::render::cpu::detail {

template <class T>
void pack_splats(const ProjectedT<T>& proj, std::vector<Splat<T>>& out) {
  const std::size_t n = proj.size();
  reserve_huge(out, n);
  out.resize(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      if (proj.radii[i] <= 0) continue;
      const auto& cn = proj.conics[i];
      const auto& col = proj.colors[i];
      const auto& ext = proj.extents[i];
      out[i] = {proj.means2d[i].x(),
                proj.means2d[i].y(),
                cn[0],
                cn[1],
                cn[2],
                proj.opacities[i],
                col[0],
                col[1],
                col[2],
                proj.depths[i],
                ext[0],
                ext[1],
                ext[2],
                {}};
    }
  });
}

template void pack_splats<float>(const ProjectedT<float>&, std::vector<Splat<float>>&);
template void pack_splats<double>(const ProjectedT<double>&, std::vector<Splat<double>>&);

}  // namespace rmgs::render::cpu::detail
