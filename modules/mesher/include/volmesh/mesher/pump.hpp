// Sliver pumping (paper, section 6.2), the post-process of Cheng, Dey, Edelsbrunner, Facello and Teng
// (2000), on the refiner's own weighted (regular) triangulation: vertices of slivers, worst sliver first,
// get a weight w in [0, (weight_bound N(p))^2] (N(p): distance to the nearest other vertex) chosen among the
// weights where p's star changes, the one that maximises the worst quality in the star. The boundary is
// kept: a weight is taken only if the boundary and interface triangles, with their label pairs, stay
// exactly the same (new tets take the label of the tets they replace). No vertex moves, none is added or
// removed.
#pragma once

#include <cstdint>
#include <functional>
#include <string_view>

#include "volmesh/core/reporter.hpp"
#include "volmesh/mesher/refine.hpp"

namespace volmesh {

enum class PumpQuality { MinDihedral, RadiusRatio };

struct PumpCriteria {
  PumpQuality quality = PumpQuality::MinDihedral;
  double target = 15;         // tets below (degrees, or radius ratio r/R in (0, 1/3]) are slivers to pump
  double weight_bound = 0.45; // w < 1/2: no vertex can become hidden (weights stay below N(p)^2 / 4)
  double time_limit_s = 0;    // 0: none
  int max_events = 48;        // star changes tried per vertex
  // Throws Error(InvalidArgument) naming the field ("target", "weight_bound", ...).
  void validate() const;
};

enum class PumpStop {
  Target,         // no labelled tet is below the target
  NoImprovement,  // some are, and no weight of their vertices improves them without changing the boundary
  TimeLimit,      // PumpCriteria::time_limit_s
};
// "target", "no improvement", "time limit": for reports.
std::string_view to_string(PumpStop stop);

struct PumpResult {
  PumpStop stopped_by = PumpStop::Target;
  double seconds = 0;
  std::int64_t slivers_before = 0, slivers_after = 0;  // labelled tets below the target
  std::int64_t pumped = 0;                             // weight changes made
  double min_quality_before = 0, min_quality_after = 0;  // over the labelled tets (infinite if there is none)
};

// For tests: called after each weight change, with the complex as it is then.
using PumpObserver = std::function<void(const MeshComplex&)>;

// Pumps `complex` in place. Call it after refinement (the complex is then not refined further). Throws
// Error(InvalidArgument) for bad criteria, Error(Cancelled) when the reporter asks to stop. `threads`: 0
// for every core; the result is the same for any count.
PumpResult pump(MeshComplex& complex, const PumpCriteria& criteria, Reporter& reporter = null_reporter(),
                const PumpObserver& after_each_move = {}, int threads = 1);

}  // namespace volmesh
