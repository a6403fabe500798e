// voxelize: a cell is occupied when its centre is inside the mesh (and, with
// Fill::InteriorAndSurface, when the surface passes through it), inside being decided by signed ray
// crossings. Along a ray, each triangle crossed adds +1 or -1 by which way it faces, so the sum
// of the crossings before a point is its winding number: nonzero inside any of several
// overlapping closed parts, whichever way the mesh is oriented. Seven families of parallel rays
// (the three axes and the four body diagonals) pass through every cell centre, and each ray is
// read from both ends; the cell is occupied when most of the 14 half-rays say inside, so a small
// hole, which fools only the rays through it, does not flip them.
//
// Robustness: a ray that meets a shared edge or vertex exactly must count it once. The
// point-in-triangle test uses edge functions that are exactly antisymmetric in floating point
// (the edge p->q of one triangle gives exactly minus the value of q->p of its neighbour), and
// an exact zero is decided as if the ray were moved by an infinitesimal fixed offset, so of the
// triangles around an edge or vertex exactly the right ones claim it.
//
// Cost: each triangle is tested only against the ray columns inside its 2-D bounding box, and
// a crossing is added to the first cell after it; one sweep per ray then sums them up.
#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <iterator>

#include "engine/error.hpp"
#include "voxels.hpp"

namespace nvs::data {

namespace {

constexpr int kMaxDim = 256;  // the per-family crossing counts take 4 * dim^3 bytes

// Rays along grid axis w, moving (tu, tv) cells along u = w + 1 and v = w + 2 (mod 3, a
// right-handed frame) per cell along w. Each family has one ray through every cell centre.
struct RayFamily {
  int w, tu, tv;
};
constexpr RayFamily kFamilies[] = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {2, 1, 1}, {2, 1, -1}, {2, -1, 1}, {2, -1, -1}};
constexpr int kHalfRays = 2 * int(std::size(kFamilies));

// Twice the signed area of (x, p, q) in the ray's 2-D cross-section, and its sign; an exact zero
// takes the sign it gets when x moves by (eps, eps^2), so it is still antisymmetric in p, q.
inline int edge_sign(const glm::dvec3& p, const glm::dvec3& q, double xu, double xv, double& area) {
  area = (p.x - xu) * (q.y - xv) - (p.y - xv) * (q.x - xu);
  if (area != 0) return area > 0 ? 1 : -1;
  if (p.y != q.y) return p.y > q.y ? 1 : -1;
  if (p.x != q.x) return q.x > p.x ? 1 : -1;
  return 0;
}

// Narrows [klo, khi] to the cells k of a ray along which one cell index, a + t k, stays in [0, dim).
inline void clip_range(int a, int t, int dim, int& klo, int& khi) {
  if (t > 0) {
    klo = std::max(klo, -a);
    khi = std::min(khi, dim - 1 - a);
  } else if (t < 0) {
    klo = std::max(klo, a - (dim - 1));
    khi = std::min(khi, a);
  }
}

// x as an int in [lo, hi] (x may be far outside the int range).
inline int clamp_to(double x, int lo, int hi) { return x < lo ? lo : x > hi ? hi : int(x); }

class FamilyCaster {
 public:
  FamilyCaster(int dim, RayFamily f) : dim_(dim), f_(f) {
    alo_ = f.tu > 0 ? -(dim - 1) : 0;
    blo_ = f.tv > 0 ? -(dim - 1) : 0;
    na_ = f.tu ? 2 * dim - 1 : dim;
    nb_ = f.tv ? 2 * dim - 1 : dim;
    first_crossing_.assign(size_t(dim) * dim * dim, 0);
    ray_total_.assign(size_t(na_) * nb_, 0);
  }

  // `grid` holds the vertices in cell units (a cell centre at integer coordinates).
  void cast(const std::vector<glm::dvec3>& grid, const std::vector<uint32_t>& indices) {
    const int u = (f_.w + 1) % 3, v = (f_.w + 2) % 3;
    // Sheared so that the rays run along +z: (ray column u, ray column v, position along w).
    std::vector<glm::dvec3> s(grid.size());
    for (size_t i = 0; i < grid.size(); ++i)
      s[i] = {grid[i][u] - f_.tu * grid[i][f_.w], grid[i][v] - f_.tv * grid[i][f_.w], grid[i][f_.w]};
    for (size_t t = 0; t + 2 < indices.size(); t += 3)
      triangle(s[indices[t]], s[indices[t + 1]], s[indices[t + 2]]);
  }

  // Adds this family's two votes (one per ray direction) to each cell.
  void vote(std::vector<uint8_t>& votes) const {
    const int u = (f_.w + 1) % 3, v = (f_.w + 2) % 3;
    for (int a = alo_; a < alo_ + na_; ++a)
      for (int b = blo_; b < blo_ + nb_; ++b) {
        int klo, khi;
        ray_cells(a, b, klo, khi);
        const int32_t total = ray_total_[column(a, b)];
        int32_t before = 0;
        for (int k = klo; k <= khi; ++k) {
          int c[3];
          c[u] = a + f_.tu * k;
          c[v] = b + f_.tv * k;
          c[f_.w] = k;
          before += first_crossing_[local(c[u], c[v], k)];
          votes[(size_t(c[0]) * dim_ + c[1]) * dim_ + c[2]] += uint8_t((before != 0) + (total - before != 0));
        }
      }
  }

 private:
  void triangle(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2) {
    const double umin = std::min({p0.x, p1.x, p2.x}), umax = std::max({p0.x, p1.x, p2.x});
    const double vmin = std::min({p0.y, p1.y, p2.y}), vmax = std::max({p0.y, p1.y, p2.y});
    const int a0 = clamp_to(std::ceil(umin), alo_, alo_ + na_), a1 = clamp_to(std::floor(umax), alo_ - 1, alo_ + na_ - 1);
    const int b0 = clamp_to(std::ceil(vmin), blo_, blo_ + nb_), b1 = clamp_to(std::floor(vmax), blo_ - 1, blo_ + nb_ - 1);
    for (int a = a0; a <= a1; ++a)
      for (int b = b0; b <= b1; ++b) {
        double e01, e12, e20;
        const int s = edge_sign(p0, p1, a, b, e01);
        if (s == 0 || edge_sign(p1, p2, a, b, e12) != s || edge_sign(p2, p0, a, b, e20) != s) continue;
        // The crossing's position along the ray, from barycentric weights that all have the
        // sign s, so it stays within the triangle's extent even for a sliver.
        const double sum = e01 + e12 + e20;
        const double w = sum != 0 ? (e12 * p0.z + e20 * p1.z + e01 * p2.z) / sum : (p0.z + p1.z + p2.z) / 3;
        // A triangle facing along the ray (s > 0) is where an outward mesh is left.
        const int32_t crossing = -s;
        ray_total_[column(a, b)] += crossing;
        int klo, khi;
        ray_cells(a, b, klo, khi);
        const double first = std::floor(w) + 1;  // the first cell centre past the crossing
        if (klo > khi || first > khi) continue;
        const int k = first < klo ? klo : int(first);
        first_crossing_[local(a + f_.tu * k, b + f_.tv * k, k)] += crossing;
      }
  }

  void ray_cells(int a, int b, int& klo, int& khi) const {
    klo = 0;
    khi = dim_ - 1;
    clip_range(a, f_.tu, dim_, klo, khi);
    clip_range(b, f_.tv, dim_, klo, khi);
  }
  size_t column(int a, int b) const { return size_t(a - alo_) * nb_ + size_t(b - blo_); }
  size_t local(int i, int j, int k) const { return (size_t(i) * dim_ + j) * dim_ + k; }

  int dim_;
  RayFamily f_;
  int alo_, blo_, na_, nb_;
  std::vector<int32_t> first_crossing_;  // per cell (u, v, w order): crossings just before it
  std::vector<int32_t> ray_total_;       // per ray: all its crossings
};

// Marks the cells that points on each triangle, at most a quarter of a cell apart, fall in.
void mark_surface(const std::vector<glm::dvec3>& cells, const std::vector<uint32_t>& indices, VoxelGrid& grid) {
  const int dim = grid.dim;
  for (size_t t = 0; t + 2 < indices.size(); t += 3) {
    const glm::dvec3 a = cells[indices[t]], b = cells[indices[t + 1]], c = cells[indices[t + 2]];
    const double longest = std::max({glm::length(b - a), glm::length(c - a), glm::length(c - b)});
    const int n = std::max(1, int(std::ceil(longest * 4.0)));
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        const glm::dvec3 p = a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n);
        const int x = int(std::floor(p.x + 0.5)), y = int(std::floor(p.y + 0.5)), z = int(std::floor(p.z + 0.5));
        if (x >= 0 && y >= 0 && z >= 0 && x < dim && y < dim && z < dim) grid.occupied[grid.index(x, y, z)] = 1;
      }
  }
}

}  // namespace

VoxelGrid voxelize(const Mesh& mesh, int dim, Fill fill) {
  if (dim < 1 || dim > kMaxDim)
    throw Error("voxelize: grid size " + std::to_string(dim) + " is out of range (1 to " + std::to_string(kMaxDim) + ")");
  validate(mesh, "voxelize");
  VoxelGrid grid = VoxelGrid::empty(dim);
  std::vector<glm::dvec3> cells(mesh.vertices.size());
  for (size_t i = 0; i < cells.size(); ++i)
    cells[i] = (glm::dvec3(mesh.vertices[i].position) - glm::dvec3(grid.translate)) / double(grid.scale) * double(dim) - 0.5;
  std::vector<uint8_t> votes(grid.occupied.size(), 0);
  for (const RayFamily& f : kFamilies) {
    FamilyCaster caster(dim, f);
    caster.cast(cells, mesh.indices);
    caster.vote(votes);
  }
  for (size_t i = 0; i < votes.size(); ++i) grid.occupied[i] = votes[i] > kHalfRays / 2;
  if (fill == Fill::InteriorAndSurface) mark_surface(cells, mesh.indices, grid);
  return grid;
}

}  // namespace nvs::data
