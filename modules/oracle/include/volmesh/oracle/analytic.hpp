// Analytic domains for tests and for the paper's figures: each is made of polynomial level functions
// (region i = {f_i < 0}) and a rule giving the label from which regions contain the point. Along a segment
// each f_i is a univariate polynomial of its degree, so crossings are exact roots, like the image oracles'.
// Their grid frame is the world frame (mm).
#pragma once

#include <functional>
#include <vector>

#include "volmesh/image/volume.hpp"
#include "volmesh/oracle/oracle.hpp"

namespace volmesh {

struct LevelFunction {
  std::function<double(Vec3)> f;  // a polynomial in x, y, z
  int degree = 2;                 // its total degree (<= 4)
};

class AnalyticOracle final : public Oracle {
 public:
  // `label_of(inside)` gets inside[i] = (f_i(p) < 0) and returns the label at p.
  AnalyticOracle(std::vector<LevelFunction> levels, std::function<Label(const std::vector<bool>&)> label_of, Box3 box,
                 std::vector<Label> labels, int seed_resolution = 48);

  Label subdomain_at(Vec3 p) const override;
  void crossings(Vec3 a, Vec3 b, std::vector<Crossing>& out) const override;
  Box3 bounding_box() const override { return box_; }
  // Sign changes of the labels along the edges of a seed_resolution^3 grid over the box, refined exactly.
  std::vector<SurfaceSeed> seeds() const override;
  // Components of at most `max_points` points of the same seed grid.
  ComponentCensus component_census(const KeepComponent& keep, int volume_samples = 0) const override;
  std::vector<Label> labels() const override { return labels_; }

  // f_0 at p: for one-level shapes, a signed function (negative inside) to sample into an image.
  double level(Vec3 p, std::size_t i = 0) const { return levels_[i].f(p); }

 private:
  // The labels' classes on the seed grid over the box (1 + the label's index; 0 outside), and its spacing.
  Volume node_classes(Vec3& spacing) const;
  std::vector<LevelFunction> levels_;
  std::function<Label(const std::vector<bool>&)> label_of_;
  Box3 box_;
  std::vector<Label> labels_;
  int seed_resolution_;
};

AnalyticOracle make_sphere(Vec3 center, double radius_mm);
// A torus around the z axis through `center`: tube centre circle of radius `major_mm`, tube radius `minor_mm`.
AnalyticOracle make_torus(Vec3 center, double major_mm, double minor_mm);
// Two disjoint balls of label 1.
AnalyticOracle make_two_spheres(Vec3 c1, double r1_mm, Vec3 c2, double r2_mm);
// Concentric balls r1 < r2 < r3: label 1 inside r1, 2 between r1 and r2, 3 between r2 and r3.
AnalyticOracle make_nested_spheres(Vec3 center, double r1_mm, double r2_mm, double r3_mm);
// x^4 - 5x^2 + y^4 - 5y^2 + z^4 - 5z^2 + 11.8 < 0, scaled by `scale` (mm per unit): genus 5.
AnalyticOracle make_tanglecube(double scale_mm = 1.0);

// An image of `field` sampled at the voxel centres of `geometry` (world = index_to_world), as float32.
// Sampling a signed distance gives a grey-level image whose isosurface at 0 is the shape.
Volume sample_field(const std::function<double(Vec3)>& field, const ImageGeometry& geometry);

// A label map (uint8) of `oracle` sampled at the voxel centres of `geometry`; labels must fit in 0..255.
Volume sample_labels(const Oracle& oracle, const ImageGeometry& geometry);

}  // namespace volmesh
