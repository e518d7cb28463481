// SIMD kernels of the soft rasterizer (soft_rasterize_simd.h). Highway's foreach_target compiles this file
// once per x86 instruction set (SSSE3 … AVX-512); the table at the end picks the best the CPU runs.
// Only Highway's headers are used: its shared library runs rdtscp when loaded, which valgrind (callgrind,
// memcheck) cannot execute, so the dispatch asks the CPU itself (__builtin_cpu_supports, which also checks
// that the OS saves the AVX registers).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "libshape/core/error.h"
#include "libshape/render/soft_rasterize_simd.h"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "libshape/render/soft_rasterize_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/contrib/math/math-inl.h>
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace shape::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// The float kernels. Lengths are in units of the cut-off radius r, so a kept pair has d ≤ 1 whatever σ
// (float neither under- nor overflows) and x = d²·κ with κ = r²/σ. Every lane is one pixel of one face;
// its per-edge values (s_k, the signed distance to edge line k; t_k, the position of the foot along the
// segment; q_k, the pixel minus p_k) are affine in the lane's pixel offset (dx, dy) from an origin whose
// values were taken in double, so the float rounding scales with those offsets (at most 2N pixels), not
// with the face or the image.

// The vector constants and the outputs every evaluation shares.
template <class D>
struct Context {
  using V = hn::Vec<D>;
  D d;
  V zero, one, neg_one, cull, kappa, x_max;
  double inv_sigma, log_eps;
  int width;
  double* log_t;
  SoftPairs* pairs;
  size_t n;
};

// One vector's results: per kept lane log(1 − D) (delta), D·δ (signed) and the nearest edge (0, 1, 2).
template <class D>
struct LaneResults {
  hn::Vec<D> delta, Dsig, edge;
  hn::Mask<D> touched, keep;  // lanes whose pixel sum changes (kept or deep); lanes that are a pair
};

template <class D, class M>
HWY_INLINE uint64_t MaskBits(D d, M m) {
  uint8_t bits[8] = {0};
  hn::StoreMaskBits(d, m, bits);
  uint64_t b = 0;
  std::memcpy(&b, bits, sizeof b);
  return b;
}

// Evaluates one vector of (pixel, face) lanes. `src` gives, per edge k, s_k, the unclamped t_k, q_k and e_k
// (all in units of r but t); `valid` the lanes that hold a pixel. False when no lane's pixel changes.
template <class D, class Src>
HWY_INLINE bool Evaluate(const Context<D>& cx, const Src& src, hn::Mask<D> valid, LaneResults<D>& out) {
  using V = hn::Vec<D>;
  const D d = cx.d;
  const V s0 = src.s(0), s1 = src.s(1), s2 = src.s(2);
  // The face lies in the half-plane s_k ≥ 0: a pixel with s_k < −r is farther than r. (A degenerate face
  // has s_k = −r/2: never far, inside or deep.)
  const auto far = hn::Or(hn::Or(hn::Lt(s0, cx.neg_one), hn::Lt(s1, cx.neg_one)), hn::Lt(s2, cx.neg_one));
  const auto near = hn::AndNot(far, valid);
  if (hn::AllFalse(d, near)) return false;
  const auto inside =
      hn::And(near, hn::And(hn::Ge(s0, cx.zero), hn::And(hn::Ge(s1, cx.zero), hn::Ge(s2, cx.zero))));
  const auto deep =
      hn::And(near, hn::And(hn::Gt(s0, cx.one), hn::And(hn::Gt(s1, cx.one), hn::Gt(s2, cx.one))));
  const auto rest = hn::AndNot(deep, near);
  V delta = cx.zero, Dsig = cx.zero, bk = cx.zero;
  auto keep = hn::FirstN(d, 0);
  if (!hn::AllFalse(d, rest)) {
    // Squared distance to each edge segment; the nearest of the three is the nearest boundary point, inside
    // or outside. (The backward pass recomputes that point in double.)
    V best = hn::Set(d, HUGE_VALF);
    for (int k = 0; k < 3; ++k) {
      const V t = hn::Min(hn::Max(src.t(k), cx.zero), cx.one);
      const V rx = hn::NegMulAdd(t, src.ex(k), src.qx(k)), ry = hn::NegMulAdd(t, src.ey(k), src.qy(k));
      const V d2 = hn::MulAdd(rx, rx, hn::Mul(ry, ry));
      const auto closer = hn::Lt(d2, best);
      best = hn::IfThenElse(closer, d2, best);
      if (k > 0) bk = hn::IfThenElse(closer, hn::Set(d, static_cast<float>(k)), bk);
    }
    keep = hn::And(rest, hn::Or(inside, hn::Le(best, cx.cull)));
    if (!hn::AllFalse(d, keep)) {
      // log(1 − D) = −softplus(x) = −max(x, 0) − log(1 + e^−|x|). Kept pairs have |x| ≤ κ; the clamp only
      // keeps the dropped lanes in Exp's range. log(1 + e) rather than log1p(e): 1 + e rounds by at most
      // 2^−24, an absolute error below 1.2e-7 in the sum, the size of x's own rounding, without log1p's
      // division.
      const V xa = hn::Min(hn::Mul(best, cx.kappa), cx.x_max);
      const V e = hn::Exp(d, hn::Neg(xa));
      const V one_e = hn::Add(cx.one, e);
      delta = hn::Neg(hn::Add(hn::IfThenElseZero(inside, xa), hn::Log(d, one_e)));
      // D·δ = sigmoid(±|x|)·δ: 1/(1 + e) inside, −e/(1 + e) outside.
      Dsig = hn::Div(hn::IfThenElse(inside, cx.one, hn::Neg(e)), one_e);
    }
  }
  out.touched = hn::Or(deep, keep);
  if (hn::AllFalse(d, out.touched)) return false;
  out.keep = keep, out.delta = delta, out.Dsig = Dsig, out.edge = bk;
  return true;
}

#if HWY_TARGET > HWY_AVX3
// For each mask of up to 8 lanes, the indices of its set lanes, first to last (0 past them).
struct CompressTable {
  uint8_t lanes[256][8];
  constexpr CompressTable() : lanes() {
    for (int m = 0; m < 256; ++m)
      for (int l = 0, k = 0; l < 8; ++l)
        if ((m >> l) & 1) lanes[m][k++] = static_cast<uint8_t>(l);
  }
};
static_assert(HWY_LANES(float) <= 8, "the table covers up to 8 lanes");
constexpr CompressTable kCompressTable;
#endif

// Appends the kept lanes' pairs (pixel, the nearest edge's endpoints idx_k, idx_{k+1}, w = D·δ/σ in double),
// then adds each touched lane's term to its pixel (log ε, in double, for a deep one) one lane at a time,
// since lanes may share a pixel.
template <class D, class VI = hn::Vec<hn::RebindToSigned<D>>>
HWY_INLINE void Commit(Context<D>& cx, const LaneResults<D>& r, VI pixel, VI idx0, VI idx1, VI idx2) {
  const D d = cx.d;
  const hn::RebindToSigned<D> di;
  SoftPairs& p = *cx.pairs;
  if (!hn::AllFalse(d, r.keep)) {
    const auto e1 = hn::RebindMask(di, hn::Eq(r.edge, cx.one)),
               e2 = hn::RebindMask(di, hn::Gt(r.edge, cx.one));
    const VI a = hn::IfThenElse(e1, idx1, hn::IfThenElse(e2, idx2, idx0));
    const VI b = hn::IfThenElse(e1, idx2, hn::IfThenElse(e2, idx0, idx1));
    // Compressed in registers and stored whole (the arrays have a vector's slack): the same order as one
    // lane at a time, on every target.
    const size_t n = cx.n;
#if HWY_TARGET <= HWY_AVX3
    // AVX-512's compress into a register (its compressing store to memory is slow on some CPUs).
    const auto keep = hn::RebindMask(di, r.keep);
    const auto pack_i = [&](VI v) HWY_ATTR { return hn::Compress(v, keep); };
    const auto pack_f = [&](hn::Vec<D> v) HWY_ATTR { return hn::Compress(v, r.keep); };
    const size_t kept = hn::CountTrue(d, r.keep);
#else
    // Highway's emulated Compress builds its lookup table on the stack at every call: one permutation from
    // a static table instead, applied to the four vectors.
    const uint64_t bits = MaskBits(d, r.keep);
    const hn::Rebind<uint8_t, decltype(di)> d8;
    const auto lanes = hn::PromoteTo(di, hn::LoadU(d8, kCompressTable.lanes[bits]));
    const auto perm_i = hn::IndicesFromVec(di, lanes);
    const auto perm_f = hn::IndicesFromVec(d, lanes);
    const auto pack_i = [&](VI v) HWY_ATTR { return hn::TableLookupLanes(v, perm_i); };
    const auto pack_f = [&](hn::Vec<D> v) HWY_ATTR { return hn::TableLookupLanes(v, perm_f); };
    const size_t kept = static_cast<size_t>(__builtin_popcountll(bits));
#endif
    hn::StoreU(pack_i(pixel), di, p.pixel.data() + n);
    hn::StoreU(pack_i(a), di, p.a.data() + n);
    hn::StoreU(pack_i(b), di, p.b.data() + n);
    alignas(64) float Dsig[HWY_LANES(float)];
    hn::Store(pack_f(r.Dsig), d, Dsig);
    double* w = p.w.data() + n;
    for (size_t l = 0; l < kept; ++l) w[l] = Dsig[l] * cx.inv_sigma;  // in double
    cx.n = n + kept;
  }
  alignas(64) int32_t px[HWY_LANES(float)];
  alignas(64) float delta[HWY_LANES(float)];
  hn::Store(pixel, di, px);
  hn::Store(r.delta, d, delta);
  const uint64_t kept = MaskBits(d, r.keep);
  for (uint64_t l = MaskBits(d, r.touched); l != 0; l &= l - 1) {
    const int lane = __builtin_ctzll(l);
    cx.log_t[px[lane]] += (kept >> lane) & 1 ? static_cast<double>(delta[lane]) : cx.log_eps;
  }
}

// Small boxes, one face per lane (structure of arrays, faces in the order of increasing box area, padded
// with empty faces to a multiple of the lanes): lane i of group g is pixel m of face g·N + i's box.
enum SmallField { kS0, kSX, kSY, kT0, kTX, kTY, kQX, kQY, kEX, kEY, kPerEdge };
enum SmallFaceField { kArea = 3 * kPerEdge, kBw, kInvBw, kFloatFields };
enum SmallIntField { kPix0, kIdx0, kIdx1, kIdx2, kIntFields };
struct SmallFaces {
  size_t stride = 0;  // entries per field
  std::vector<float> f;
  std::vector<int32_t> i;
  const float* field(int k, SmallField q) const { return f.data() + (kPerEdge * k + q) * stride; }
};

template <class D>
struct SmallSource {
  using V = hn::Vec<D>;
  D d;
  const SmallFaces* sf;
  size_t at;
  V dx, dy, q_x, q_y;
  V load(int k, SmallField q) const { return hn::LoadU(d, sf->field(k, q) + at); }
  V s(int k) const { return hn::MulAdd(load(k, kSY), dy, hn::MulAdd(load(k, kSX), dx, load(k, kS0))); }
  V t(int k) const { return hn::MulAdd(load(k, kTY), dy, hn::MulAdd(load(k, kTX), dx, load(k, kT0))); }
  V qx(int k) const { return hn::MulAdd(q_x, dx, load(k, kQX)); }
  V qy(int k) const { return hn::MulAdd(q_y, dy, load(k, kQY)); }
  V ex(int k) const { return load(k, kEX); }
  V ey(int k) const { return load(k, kEY); }
};

// A face's per-edge values at the centre (uo, vo) of pixel (xo, yo), and their steps per pixel, in the
// units above, as double.
struct EdgeForms {
  double s0[3], sx[3], sy[3], t0[3], tx[3], ty[3], qx[3], qy[3], ex[3], ey[3];
};
void edge_forms(const RasterFace& f, double uo, double vo, double du, double dv, double inv_r, EdgeForms& e) {
  for (int k = 0; k < 3; ++k) {
    const double qx = uo - f.px[k], qy = vo - f.py[k];
    e.s0[k] = f.degenerate ? -0.5 : (f.ex[k] * qy - f.ey[k] * qx) * f.nscale[k] * inv_r;
    e.sx[k] = -f.ey[k] * f.nscale[k] * du * inv_r;
    e.sy[k] = f.ex[k] * f.nscale[k] * dv * inv_r;
    e.t0[k] = (qx * f.ex[k] + qy * f.ey[k]) * f.inv_len2[k];
    e.tx[k] = f.ex[k] * f.inv_len2[k] * du;
    e.ty[k] = f.ey[k] * f.inv_len2[k] * dv;
    e.qx[k] = qx * inv_r, e.qy[k] = qy * inv_r;
    e.ex[k] = f.ex[k] * inv_r, e.ey[k] = f.ey[k] * inv_r;
  }
}

// One face's chunk of lanes at offsets (dx, dy) from the origin of `e` (broadcast constants).
template <class D>
struct ChunkSource {
  using V = hn::Vec<D>;
  D d;
  const EdgeForms* e;
  V dx, dy, q_x, q_y;
  V set(double x) const { return hn::Set(d, static_cast<float>(x)); }
  V s(int k) const { return hn::MulAdd(set(e->sy[k]), dy, hn::MulAdd(set(e->sx[k]), dx, set(e->s0[k]))); }
  V t(int k) const { return hn::MulAdd(set(e->ty[k]), dy, hn::MulAdd(set(e->tx[k]), dx, set(e->t0[k]))); }
  V qx(int k) const { return hn::MulAdd(q_x, dx, set(e->qx[k])); }
  V qy(int k) const { return hn::MulAdd(q_y, dy, set(e->qy[k])); }
  V ex(int k) const { return set(e->ex[k]); }
  V ey(int k) const { return set(e->ey[k]); }
};

// Boxes of at most kSmallArea pixels and kSmallSide pixels a side go one face per lane: at the coarse stages
// most faces cover one to a few pixels, which would leave a face's own vector mostly idle. The side bounds
// the lanes' offsets from the box's corner, hence the float rounding.
constexpr int kSmallArea = 64, kSmallSide = 16;

// The lanes' work is laid out in blocks of kBlock lanes whatever the vector width (AVX-512's 16 floats, two
// AVX2 vectors, four SSE ones): each lane's origin and the order of the sums into a pixel do not depend on
// the instruction set, so the targets with FMA (AVX2, AVX-512) give bit-identical results.
constexpr size_t kBlock = 16;
static_assert(kBlock % HWY_LANES(float) == 0, "a block is a whole number of vectors");

// The forward pass's buffers, per thread and reused. Behind a call: in a shared library GCC otherwise
// recomputes a thread_local's address (a call to __tls_get_addr) at many of its uses in the loops.
struct Scratch {
  std::vector<int32_t> box;  // per face: x0, y0, x1, y1 (x1 < x0: no box)
  std::vector<uint32_t> order;
  SmallFaces sf;
};
HWY_NOINLINE Scratch& forward_scratch() {
  thread_local Scratch s;
  return s;
}

void SoftForward(const FaceList& faces, const RasterConstants& c, double* log_t, SoftPairs& pairs) {
  using D = hn::ScalableTag<float>;
  using V = hn::Vec<D>;
  const D d;
  const hn::RebindToSigned<D> di;
  const hn::ScalableTag<double> dd;  // the set-up, in double
  const hn::Rebind<int32_t, decltype(dd)> d32;
  const hn::Rebind<float, decltype(dd)> dfh;
  const hn::RebindToSigned<decltype(dd)> d64;
  using VD = hn::Vec<decltype(dd)>;
  const size_t N = hn::Lanes(d), Nd = hn::Lanes(dd);
  const int W = c.width, H = c.height;
  const double du = 2.0 / W, dv = -2.0 / H;  // the step from one pixel centre to the next in u and in v
  const double inv_r = 1.0 / c.r;
  Context<D> cx;
  cx.d = d;
  cx.zero = hn::Zero(d), cx.one = hn::Set(d, 1.0f), cx.neg_one = hn::Set(d, -1.0f);
  cx.cull = hn::Set(d, static_cast<float>(c.cull_d2 * inv_r * inv_r));
  cx.kappa = hn::Set(d, static_cast<float>(c.cull_d2 * c.inv_sigma));
  cx.x_max = hn::Set(d, 80.0f);
  cx.log_eps = c.log_eps, cx.inv_sigma = c.inv_sigma, cx.width = W, cx.log_t = log_t, cx.pairs = &pairs;
  cx.n = pairs.count;
  const V q_x = hn::Set(d, static_cast<float>(du * inv_r)), q_y = hn::Set(d, static_cast<float>(dv * inv_r));
  const V iota = hn::Iota(d, 0.0f), half = hn::Set(d, 0.5f);
  LaneResults<D> res;
  Scratch& scratch = forward_scratch();
  std::vector<int32_t>& box = scratch.box;
  std::vector<uint32_t>& order = scratch.order;
  SmallFaces& sf = scratch.sf;
  const size_t nf = faces.count;

  // Every face's widened pixel box, as setup_face computes it (the same double operations), a vector of
  // faces at a time; a vertex behind the eye has NaN coordinates.
  box.resize(4 * (nf + Nd));
  alignas(64) int32_t ta[HWY_LANES(double)], tb[HWY_LANES(double)], tc[HWY_LANES(double)];
  const auto gather3 = [&](size_t j, size_t m, const int32_t* a, const int32_t* b, const int32_t* cc,
                           VD(&u)[3], VD(&v)[3]) HWY_ATTR {
    for (size_t l = 0; l < Nd; ++l) {  // lanes past m repeat the last face
      const size_t s = j + std::min(l, m - 1);
      ta[l] = a[s], tb[l] = b[s], tc[l] = cc[s];
    }
    const int32_t* t[3] = {ta, tb, tc};
    for (int k = 0; k < 3; ++k) {
      const auto i = hn::PromoteTo(d64, hn::LoadU(d32, t[k]));
      u[k] = hn::GatherIndex(dd, faces.u, i), v[k] = hn::GatherIndex(dd, faces.v, i);
    }
  };
  const VD rv = hn::Set(dd, c.r), onev = hn::Set(dd, 1.0), halfv = hn::Set(dd, 0.5), zerov = hn::Zero(dd);
  const VD Wv = hn::Set(dd, W), Hv = hn::Set(dd, H);
  for (size_t j = 0; j < nf; j += Nd) {
    const size_t m = std::min(Nd, nf - j);
    VD u[3], v[3];
    gather3(j, m, faces.a, faces.b, faces.c, u, v);
    auto ok = hn::FirstN(dd, m);
    for (int k = 0; k < 3; ++k) ok = hn::And(ok, hn::And(hn::Eq(u[k], u[k]), hn::Eq(v[k], v[k])));
    const VD umin = hn::Sub(hn::Min(hn::Min(u[0], u[1]), u[2]), rv),
             umax = hn::Add(hn::Max(hn::Max(u[0], u[1]), u[2]), rv);
    const VD vmin = hn::Sub(hn::Min(hn::Min(v[0], v[1]), v[2]), rv),
             vmax = hn::Add(hn::Max(hn::Max(v[0], v[1]), v[2]), rv);
    // Clamped in double first, so that the conversion to int cannot overflow.
    const VD x0 = hn::Min(
        hn::Max(hn::Ceil(hn::Mul(hn::Sub(hn::Mul(hn::Add(umin, onev), Wv), onev), halfv)), zerov), Wv);
    const VD x1 = hn::Max(hn::Min(hn::Floor(hn::Mul(hn::Sub(hn::Mul(hn::Add(umax, onev), Wv), onev), halfv)),
                                  hn::Sub(Wv, onev)),
                          hn::Set(dd, -1.0));
    const VD y0 = hn::Min(
        hn::Max(hn::Ceil(hn::Mul(hn::Sub(hn::Mul(hn::Sub(onev, vmax), Hv), onev), halfv)), zerov), Hv);
    const VD y1 = hn::Max(hn::Min(hn::Floor(hn::Mul(hn::Sub(hn::Mul(hn::Sub(onev, vmin), Hv), onev), halfv)),
                                  hn::Sub(Hv, onev)),
                          hn::Set(dd, -1.0));
    ok = hn::And(ok, hn::And(hn::Le(x0, x1), hn::Le(y0, y1)));
    hn::StoreU(hn::DemoteTo(d32, hn::IfThenElseZero(ok, x0)), d32, box.data() + j);
    hn::StoreU(hn::DemoteTo(d32, hn::IfThenElseZero(ok, y0)), d32, box.data() + (nf + Nd) + j);
    hn::StoreU(hn::DemoteTo(d32, hn::IfThenElse(ok, x1, hn::Set(dd, -1.0))), d32,
               box.data() + 2 * (nf + Nd) + j);
    hn::StoreU(hn::DemoteTo(d32, hn::IfThenElseZero(ok, y1)), d32, box.data() + 3 * (nf + Nd) + j);
  }
  const int32_t *bx0 = box.data(), *by0 = bx0 + (nf + Nd), *bx1 = by0 + (nf + Nd), *by1 = bx1 + (nf + Nd);

  // Sort the small boxes by area (counting sort); the large ones keep their order and are set up one at a
  // time (setup_face).
  size_t starts[kSmallArea + 2] = {0};
  const auto bucket = [&](size_t j) -> size_t {  // 0: no box; kSmallArea + 1: not small
    const int bw = bx1[j] - bx0[j] + 1, bh = by1[j] - by0[j] + 1;
    if (bw <= 0) return 0;
    if (bw > kSmallSide || bh > kSmallSide) return kSmallArea + 1;
    return std::min(static_cast<size_t>(bw) * static_cast<size_t>(bh), size_t{kSmallArea + 1});
  };
  for (size_t j = 0; j < nf; ++j) ++starts[bucket(j)];
  for (size_t a = 0, at = 0; a <= kSmallArea + 1; ++a) {
    const size_t k = starts[a];
    starts[a] = at, at += k;
  }
  order.resize(nf);
  size_t total_area = 0;
  for (size_t j = 0; j < nf; ++j) {
    total_area +=
        static_cast<size_t>(std::max(0, bx1[j] - bx0[j] + 1)) * static_cast<size_t>(by1[j] - by0[j] + 1);
    order[starts[bucket(j)]++] = static_cast<uint32_t>(j);
  }
  // After the scatter starts[a] is the end of bucket a.
  const size_t small_begin = starts[0], small_end = starts[kSmallArea], n_small = small_end - small_begin;
  reserve_pairs(pairs, cx.n + total_area + N);

  // The small faces' per-edge forms at their box's corner, a vector of faces at a time, into the
  // structure of arrays (padding: area 0, no lane valid).
  sf.stride = (n_small + kBlock - 1) / kBlock * kBlock;
  sf.f.resize(kFloatFields * sf.stride);
  sf.i.resize(kIntFields * sf.stride);
  std::fill(sf.f.begin() + kArea * sf.stride + n_small, sf.f.begin() + (kArea + 1) * sf.stride, 0.0f);
  const uint32_t* small = order.data() + small_begin;
  const VD du_v = hn::Set(dd, du), dv_v = hn::Set(dd, dv), inv_r_v = hn::Set(dd, inv_r);
  const VD u_off = hn::Set(dd, 1.0 / W - 1.0), v_off = hn::Set(dd, 1.0 - 1.0 / H);
  alignas(64) int32_t tx0[HWY_LANES(double)], ty0[HWY_LANES(double)];
  alignas(64) int32_t sa[HWY_LANES(double)], sb[HWY_LANES(double)], sc[HWY_LANES(double)];
  for (size_t s = 0; s < n_small; s += Nd) {
    const size_t m = std::min(Nd, n_small - s);
    for (size_t l = 0; l < Nd; ++l) {
      const size_t j = small[s + std::min(l, m - 1)];
      sa[l] = faces.a[j], sb[l] = faces.b[j], sc[l] = faces.c[j], tx0[l] = bx0[j], ty0[l] = by0[j];
      if (l >= m) continue;
      const int bw = bx1[j] - bx0[j] + 1, bh = by1[j] - by0[j] + 1;
      sf.f[kArea * sf.stride + s + l] = static_cast<float>(bw * bh);
      sf.f[kBw * sf.stride + s + l] = static_cast<float>(bw);
      sf.f[kInvBw * sf.stride + s + l] = 1.0f / static_cast<float>(bw);
      sf.i[kPix0 * sf.stride + s + l] = by0[j] * W + bx0[j];
      sf.i[kIdx0 * sf.stride + s + l] = faces.a[j];
      sf.i[kIdx1 * sf.stride + s + l] = faces.b[j];
      sf.i[kIdx2 * sf.stride + s + l] = faces.c[j];
    }
    VD px[3], py[3];
    gather3(0, Nd, sa, sb, sc, px, py);
    VD ex[3], ey[3], il2[3];
    for (int k = 0; k < 3; ++k) {
      const int k1 = k == 2 ? 0 : k + 1;
      ex[k] = hn::Sub(px[k1], px[k]), ey[k] = hn::Sub(py[k1], py[k]);
      const VD l2 = hn::Add(hn::Mul(ex[k], ex[k]), hn::Mul(ey[k], ey[k]));
      il2[k] = hn::IfThenElseZero(hn::Gt(l2, zerov), hn::Div(onev, l2));
    }
    const VD area2 = hn::Sub(hn::Mul(ex[0], hn::Sub(py[2], py[0])), hn::Mul(ey[0], hn::Sub(px[2], px[0])));
    // A degenerate face has no inside: s_k = −r/2, never far, inside or deep (setup_face's nscale 0).
    const auto degenerate = hn::Or(hn::Eq(area2, zerov), hn::Not(hn::IsFinite(area2)));
    const VD uo = hn::MulAdd(hn::PromoteTo(dd, hn::LoadU(d32, tx0)), du_v, u_off);
    const VD vo = hn::MulAdd(hn::PromoteTo(dd, hn::LoadU(d32, ty0)), dv_v, v_off);
    for (int k = 0; k < 3; ++k) {
      const VD ns = hn::IfThenZeroElse(degenerate, hn::CopySign(hn::Sqrt(il2[k]), area2));
      const VD qx = hn::Sub(uo, px[k]), qy = hn::Sub(vo, py[k]);
      const VD field[kPerEdge] = {
          hn::IfThenElse(degenerate, hn::Set(dd, -0.5),
                         hn::Mul(hn::Mul(hn::Sub(hn::Mul(ex[k], qy), hn::Mul(ey[k], qx)), ns), inv_r_v)),
          hn::Mul(hn::Mul(hn::Neg(ey[k]), ns), hn::Mul(du_v, inv_r_v)),
          hn::Mul(hn::Mul(ex[k], ns), hn::Mul(dv_v, inv_r_v)),
          hn::Mul(hn::MulAdd(qx, ex[k], hn::Mul(qy, ey[k])), il2[k]),
          hn::Mul(hn::Mul(ex[k], il2[k]), du_v),
          hn::Mul(hn::Mul(ey[k], il2[k]), dv_v),
          hn::Mul(qx, inv_r_v),
          hn::Mul(qy, inv_r_v),
          hn::Mul(ex[k], inv_r_v),
          hn::Mul(ey[k], inv_r_v)};
      for (int q = 0; q < kPerEdge; ++q)
        hn::StoreU(hn::DemoteTo(dfh, field[q]), dfh, sf.f.data() + (kPerEdge * k + q) * sf.stride + s);
    }
  }
  SmallSource<D> ss{d, &sf, 0, cx.zero, cx.zero, q_x, q_y};
  const float* area = sf.f.data() + kArea * sf.stride;
  const int32_t* pix0 = sf.i.data() + kPix0 * sf.stride;
  const int32_t* idx0 = sf.i.data() + kIdx0 * sf.stride;
  const int32_t* idx1 = sf.i.data() + kIdx1 * sf.stride;
  const int32_t* idx2 = sf.i.data() + kIdx2 * sf.stride;
  const auto Wi = hn::Set(di, W);
  // A lane's pixel index from its offsets, in int32 (dy·W need not be exact in float).
  const auto lane_pixel = [&](hn::Vec<hn::RebindToSigned<D>> origin, V dy, V dx) HWY_ATTR {
    return hn::Add(origin, hn::Add(hn::Mul(hn::ConvertTo(di, dy), Wi), hn::ConvertTo(di, dx)));
  };
  for (size_t g = 0; g < n_small; g += kBlock) {
    const int slots = static_cast<int>(area[std::min(g + kBlock, n_small) - 1]);  // the block's largest
    for (int m = 0; m < slots; ++m) {
      const V M = hn::Set(d, static_cast<float>(m));
      for (size_t at = g; at < g + kBlock; at += N) {
        ss.at = at;
        const V bw = hn::LoadU(d, sf.f.data() + kBw * sf.stride + at);
        // The row ⌊(m + ½)/bw⌋, exact in float for these small m.
        ss.dy = hn::Floor(hn::Mul(hn::Add(M, half), hn::LoadU(d, sf.f.data() + kInvBw * sf.stride + at)));
        ss.dx = hn::NegMulAdd(ss.dy, bw, M);
        if (!Evaluate(cx, ss, hn::Lt(M, hn::LoadU(d, area + at)), res)) continue;
        Commit(cx, res, lane_pixel(hn::LoadU(di, pix0 + at), ss.dy, ss.dx), hn::LoadU(di, idx0 + at),
               hn::LoadU(di, idx1 + at), hn::LoadU(di, idx2 + at));
      }
    }
  }

  // Larger boxes, a face at a time: boxes at most 2N pixels wide as one run of bw·bh pixels (several rows
  // per vector), wider boxes a row at a time; the origin moves with the run's row or the row's chunk.
  ChunkSource<D> cs{d, nullptr, cx.zero, cx.zero, q_x, q_y};
  const auto chunk = [&](const RasterFace& f, int xo, int yo, hn::Mask<D> valid) HWY_ATTR {
    EdgeForms e;
    edge_forms(f, du * xo + (1.0 / W - 1.0), 1.0 + dv * yo - 1.0 / H, du, dv, inv_r, e);
    cs.e = &e;
    if (!Evaluate(cx, cs, valid, res)) return;
    Commit(cx, res, lane_pixel(hn::Set(di, yo * W + xo), cs.dy, cs.dx), hn::Set(di, f.idx[0]),
           hn::Set(di, f.idx[1]), hn::Set(di, f.idx[2]));
  };
  for (size_t j = small_end; j < nf; ++j) {
    RasterFace f;
    if (!setup_face(faces, order[j], c, f)) continue;
    const int bw = f.x1 - f.x0 + 1;
    const size_t box = static_cast<size_t>(bw) * static_cast<size_t>(f.y1 - f.y0 + 1);
    // Within a run the lane's row is ⌊(p + ½)/bw⌋, exact in float for p < 2²¹.
    if (bw <= static_cast<int>(2 * kBlock) && box < (size_t{1} << 20)) {
      const V bwv = hn::Set(d, static_cast<float>(bw)), inv_bw = hn::Set(d, 1.0f / static_cast<float>(bw));
      const V boxv = hn::Set(d, static_cast<float>(box));
      for (size_t p = 0; p < box; p += kBlock) {
        const int row = static_cast<int>(p) / bw;
        for (size_t q = p; q < std::min(p + kBlock, box); q += N) {
          const V P = hn::Add(iota, hn::Set(d, static_cast<float>(q)));
          const V y_abs = hn::Floor(hn::Mul(hn::Add(P, half), inv_bw));
          cs.dx = hn::NegMulAdd(y_abs, bwv, P);
          cs.dy = hn::Sub(y_abs, hn::Set(d, static_cast<float>(row)));
          chunk(f, f.x0, f.y0 + row, hn::Lt(P, boxv));
        }
      }
    } else {
      cs.dy = cx.zero;
      for (int y = f.y0; y <= f.y1; ++y)
        for (int x = f.x0; x <= f.x1; x += kBlock)
          for (int sub = 0; sub < static_cast<int>(kBlock) && x + sub <= f.x1; sub += static_cast<int>(N)) {
            cs.dx = hn::Add(iota, hn::Set(d, static_cast<float>(sub)));
            chunk(f, x, y, hn::FirstN(d, static_cast<size_t>(f.x1 - x - sub + 1)));
          }
    }
  }
  pairs.count = cx.n;
}

void Finalize(size_t n, const double* log_t, double* alpha) {
  const hn::ScalableTag<double> d;
  const size_t N = hn::Lanes(d);
  const auto zero = hn::Zero(d);
  size_t i = 0;
  for (; i + N <= n; i += N) {
    const auto lt = hn::LoadU(d, log_t + i);
    const auto covered = hn::Ne(lt, zero);
    // Most pixels lie outside every face's reach.
    if (hn::AllFalse(d, covered)) {
      hn::StoreU(zero, d, alpha + i);
      continue;
    }
    hn::StoreU(hn::IfThenElseZero(covered, hn::Neg(hn::Expm1(d, lt))), d, alpha + i);
  }
  for (; i < n; ++i) alpha[i] = log_t[i] == 0 ? 0.0 : -std::expm1(log_t[i]);
}

// The backward pass over the pairs, a vector of pairs at a time in double (the reference's formula,
// soft_rasterize.cpp): the pixel's centre from its index, the endpoints gathered, the nearest point on
// the segment recomputed; the sums scattered a vertex's (u, v) at a time, one lane after the other (pairs
// share vertices).
void Backward(const SoftPairs& q, int W, int H, const double* u_of, const double* v_of,
              const double* dL_dalpha, const double* alpha, double* g_uv) {
  const hn::ScalableTag<double> d;
  const hn::Rebind<int32_t, decltype(d)> d32;
  const hn::RebindToSigned<decltype(d)> di;
  using V = hn::Vec<decltype(d)>;
  const size_t N = hn::Lanes(d);
  const V zero = hn::Zero(d), one = hn::Set(d, 1.0), half = hn::Set(d, 0.5), minus_two = hn::Set(d, -2.0);
  const V Wv = hn::Set(d, W), inv_W = hn::Set(d, 1.0 / W);
  const V du = hn::Set(d, 2.0 / W), u_off = hn::Set(d, 1.0 / W - 1.0);
  const V dv = hn::Set(d, -2.0 / H), v_off = hn::Set(d, 1.0 - 1.0 / H);
  alignas(64) double ca[2 * HWY_LANES(double)], cb[2 * HWY_LANES(double)], w_tail[HWY_LANES(double)];
  alignas(64) int32_t p_tail[HWY_LANES(double)], a_tail[HWY_LANES(double)], b_tail[HWY_LANES(double)];
  for (size_t j = 0; j < q.count; j += N) {
    const size_t m = std::min(N, q.count - j);
    const int32_t *pp = q.pixel.data() + j, *pa = q.a.data() + j, *pb = q.b.data() + j;
    const double* pw = q.w.data() + j;
    if (m < N) {  // the last pairs, through a copy padded with pair 0's (its lanes not scattered)
      for (size_t l = 0; l < N; ++l) {
        const size_t s = l < m ? j + l : 0;
        p_tail[l] = q.pixel[s], a_tail[l] = q.a[s], b_tail[l] = q.b[s], w_tail[l] = q.w[s];
      }
      pp = p_tail, pa = a_tail, pb = b_tail, pw = w_tail;
    }
    const auto p32 = hn::LoadU(d32, pp);
    const auto pix = hn::PromoteTo(di, p32), ia = hn::PromoteTo(di, hn::LoadU(d32, pa)),
               ib = hn::PromoteTo(di, hn::LoadU(d32, pb));
    const V pf = hn::PromoteTo(d, p32);
    // The row ⌊(p + ½)/W⌋: exact, the quotient is at least 1/(2W) from an integer.
    const V y = hn::Floor(hn::Mul(hn::Add(pf, half), inv_W));
    const V x = hn::NegMulAdd(y, Wv, pf);
    const V u = hn::MulAdd(x, du, u_off), v = hn::MulAdd(y, dv, v_off);
    const V ua = hn::GatherIndex(d, u_of, ia), va = hn::GatherIndex(d, v_of, ia);
    const V ex = hn::Sub(hn::GatherIndex(d, u_of, ib), ua), ey = hn::Sub(hn::GatherIndex(d, v_of, ib), va);
    const V qx = hn::Sub(u, ua), qy = hn::Sub(v, va);
    const V l2 = hn::MulAdd(ex, ex, hn::Mul(ey, ey));
    const V t = hn::IfThenElseZero(
        hn::Gt(l2, zero), hn::Min(hn::Max(hn::Div(hn::MulAdd(qx, ex, hn::Mul(qy, ey)), l2), zero), one));
    const V rx = hn::NegMulAdd(t, ex, qx), ry = hn::NegMulAdd(t, ey, qy);
    const V g = hn::Mul(hn::GatherIndex(d, dL_dalpha, pix), hn::Sub(one, hn::GatherIndex(d, alpha, pix)));
    const V gx = hn::Mul(minus_two, hn::Mul(g, hn::LoadU(d, pw)));
    const V ga = hn::Mul(gx, hn::Sub(one, t)), gb = hn::Mul(gx, t);
    hn::StoreInterleaved2(hn::Mul(ga, rx), hn::Mul(ga, ry), d, ca);
    hn::StoreInterleaved2(hn::Mul(gb, rx), hn::Mul(gb, ry), d, cb);
    for (size_t l = 0; l < m; ++l) {  // each vertex's two adjacent sums: one 2-lane add
      double* a = g_uv + 2 * pa[l];
      a[0] += ca[2 * l], a[1] += ca[2 * l + 1];
      double* b = g_uv + 2 * pb[l];
      b[0] += cb[2 * l], b[1] += cb[2 * l + 1];
    }
  }
}

void IouSums(size_t n, const double* alpha, const double* target, double& inter, double& uni) {
  // Partial sums by index modulo kBlock, added in a fixed order: the same result on every target.
  const hn::ScalableTag<double> d;
  using V = hn::Vec<decltype(d)>;
  const size_t N = hn::Lanes(d), subs = kBlock / N;
  V vi[kBlock], vu[kBlock];
  for (size_t s = 0; s < subs; ++s) vi[s] = vu[s] = hn::Zero(d);
  size_t i = 0;
  for (; i + kBlock <= n; i += kBlock)
    for (size_t s = 0; s < subs; ++s) {
      const V a = hn::LoadU(d, alpha + i + s * N), t = hn::LoadU(d, target + i + s * N);
      const V at = hn::Mul(a, t);
      vi[s] = hn::Add(vi[s], at);
      vu[s] = hn::Add(vu[s], hn::Sub(hn::Add(a, t), at));
    }
  alignas(64) double pi[kBlock], pu[kBlock];
  for (size_t s = 0; s < subs; ++s) hn::Store(vi[s], d, pi + s * N), hn::Store(vu[s], d, pu + s * N);
  inter = 0, uni = 0;
  for (size_t k = 0; k < kBlock; ++k) inter += pi[k], uni += pu[k];
  for (; i < n; ++i) {
    inter += alpha[i] * target[i];
    uni += alpha[i] + target[i] - alpha[i] * target[i];
  }
}

void IouGradient(size_t n, const double* target, double inter, double uni, double s, double* out) {
  const hn::ScalableTag<double> d;
  const size_t N = hn::Lanes(d);
  const auto one = hn::Set(d, 1.0), I = hn::Set(d, inter), U = hn::Set(d, uni), S = hn::Set(d, s);
  size_t i = 0;
  for (; i + N <= n; i += N) {
    const auto t = hn::LoadU(d, target + i);
    hn::StoreU(hn::Neg(hn::Mul(hn::Sub(hn::Mul(t, U), hn::Mul(I, hn::Sub(one, t))), S)), d, out + i);
  }
  for (; i < n; ++i) out[i] = -(target[i] * uni - inter * (1 - target[i])) * s;
}

}  // namespace HWY_NAMESPACE
}  // namespace shape::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace shape {
namespace detail {
namespace {

struct Kernels {
  const char* name;
  bool (*supported)();
  decltype(&N_SSSE3::SoftForward) forward;
  decltype(&N_SSSE3::Finalize) finalize;
  decltype(&N_SSSE3::IouSums) iou_sums;
  decltype(&N_SSSE3::Backward) backward;
  decltype(&N_SSSE3::IouGradient) iou_gradient;
};

// Best first. The CPU features each Highway target assumes (hwy/targets.cc).
#define SHAPE_KERNELS(ns) &ns::SoftForward, &ns::Finalize, &ns::IouSums, &ns::Backward, &ns::IouGradient
const Kernels kKernels[] = {
#if HWY_TARGETS & HWY_AVX3
    {"AVX3",
     [] {
       return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
              __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw");
     },
     SHAPE_KERNELS(N_AVX3)},
#endif
#if HWY_TARGETS & HWY_AVX2
    {"AVX2",
     [] {
       return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
              __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2") &&
              __builtin_cpu_supports("f16c") && __builtin_cpu_supports("lzcnt") &&
              __builtin_cpu_supports("movbe");
     },
     SHAPE_KERNELS(N_AVX2)},
#endif
#if HWY_TARGETS & HWY_SSE4
    {"SSE4",
     [] {
       return __builtin_cpu_supports("sse4.2") && __builtin_cpu_supports("pclmul") &&
              __builtin_cpu_supports("aes");
     },
     SHAPE_KERNELS(N_SSE4)},
#endif
    {"SSSE3", [] { return __builtin_cpu_supports("ssse3") != 0; }, SHAPE_KERNELS(N_SSSE3)},
#if HWY_TARGETS & HWY_EMU128
    {"EMU128", [] { return true; }, SHAPE_KERNELS(N_EMU128)},
#endif
#if HWY_TARGETS & HWY_SCALAR
    {"SCALAR", [] { return true; }, SHAPE_KERNELS(N_SCALAR)},
#endif
};
#undef SHAPE_KERNELS

std::vector<const Kernels*> available() {
  std::vector<const Kernels*> k;
  __builtin_cpu_init();
  for (const Kernels& e : kKernels)
    if (e.supported()) k.push_back(&e);
  return k;
}

const std::vector<const Kernels*>& available_kernels() {
  static const std::vector<const Kernels*> k = available();
  return k;
}

std::atomic<const Kernels*> g_chosen{nullptr};

const Kernels& kernels() {
  const Kernels* k = g_chosen.load(std::memory_order_relaxed);
  return k ? *k : *available_kernels().front();
}

}  // namespace

void soft_forward_simd(const FaceList& faces, const RasterConstants& c, double* log_t, SoftPairs& pairs) {
  kernels().forward(faces, c, log_t, pairs);
}

void soft_finalize_simd(size_t n, const double* log_t, double* alpha) { kernels().finalize(n, log_t, alpha); }

void iou_sums_simd(size_t n, const double* alpha, const double* target, double& inter, double& uni) {
  kernels().iou_sums(n, alpha, target, inter, uni);
}

void soft_backward_simd(const SoftPairs& pairs, int width, int height, const double* u_of, const double* v_of,
                        const double* dL_dalpha, const double* alpha, double* g_uv) {
  kernels().backward(pairs, width, height, u_of, v_of, dL_dalpha, alpha, g_uv);
}

void iou_gradient_simd(size_t n, const double* target, double inter, double uni, double s, double* out) {
  kernels().iou_gradient(n, target, inter, uni, s, out);
}

void reserve_pairs(SoftPairs& p, size_t size) {
  if (p.pixel.size() >= size) return;
  const size_t s = std::max(size, 2 * p.pixel.size());
  p.pixel.resize(s), p.a.resize(s), p.b.resize(s), p.w.resize(s);
}

}  // namespace detail

std::vector<std::string> soft_raster_simd_targets() {
  std::vector<std::string> names;
  for (const auto* k : detail::available_kernels()) names.emplace_back(k->name);
  return names;
}

void restrict_soft_raster_simd_target(const std::string& name) {
  const detail::Kernels* chosen = nullptr;
  if (!name.empty()) {
    for (const auto* k : detail::available_kernels())
      if (name == k->name) chosen = k;
    if (!chosen) throw Error("restrict_soft_raster_simd_target: '" + name + "' is not available here");
  }
  detail::g_chosen.store(chosen);
}

}  // namespace shape
#endif
