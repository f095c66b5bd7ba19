// BC6H_UF16 codec (docs/containers.md, "BC6H": block layout, the 14 modes, the encoder's search).
// The format is the one of the Khronos Data Format Specification (section "BC6H") and of the
// Direct3D 11 functional specification; the mode table below is that table, one string per mode.
#include "engine/containers/bc6h.h"

#include <Imath/half.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>
#include <vector>

namespace probebake::engine::bc6h {

namespace {

// One header bit of a mode: which endpoint (0 = w, 1 = x, 2 = y, 3 = z: w, x the first region's
// endpoints, y, z the second's), which channel (0 r, 1 g, 2 b) and which bit of that value.
struct HeaderBit {
  std::uint8_t endpoint, channel, bit;
};

struct Mode {
  int code;       // the mode bits' value, stored from bit 0
  int code_bits;  // 2 or 5
  int regions;    // 1 or 2
  int bits;       // endpoint precision
  int delta[3];   // precision of the stored x, y, z (per channel) when transformed
  bool transformed;
  // The header after the mode bits, in stream order: "rw0-9" is bits 0 to 9 of w's red channel
  // (lowest first), "gy4" one bit, "rw15-10" bits 15 down to 10 (stored highest first).
  const char* layout;
};

// The D3D 11 numbering: modes 1-10 have two regions (3-bit indices, 5 partition bits), 11-14 one
// (4-bit indices).
// clang-format off
constexpr Mode kModes[14] = {
    {0, 2, 2, 10, {5, 5, 5}, true,
     "gy4 by4 bz4 rw0-9 gw0-9 bw0-9 rx0-4 gz4 gy0-3 gx0-4 bz0 gz0-3 bx0-4 bz1 by0-3 ry0-4 bz2 "
     "rz0-4 bz3"},
    {1, 2, 2, 7, {6, 6, 6}, true,
     "gy5 gz4 gz5 rw0-6 bz0 bz1 by4 gw0-6 by5 bz2 gy4 bw0-6 bz3 bz5 bz4 rx0-5 gy0-3 gx0-5 gz0-3 "
     "bx0-5 by0-3 ry0-5 rz0-5"},
    {2, 5, 2, 11, {5, 4, 4}, true,
     "rw0-9 gw0-9 bw0-9 rx0-4 rw10 gy0-3 gx0-3 gw10 bz0 gz0-3 bx0-3 bw10 bz1 by0-3 ry0-4 bz2 "
     "rz0-4 bz3"},
    {6, 5, 2, 11, {4, 5, 4}, true,
     "rw0-9 gw0-9 bw0-9 rx0-3 rw10 gz4 gy0-3 gx0-4 gw10 gz0-3 bx0-3 bw10 bz1 by0-3 ry0-3 bz0 "
     "bz2 rz0-3 gy4 bz3"},
    {10, 5, 2, 11, {4, 4, 5}, true,
     "rw0-9 gw0-9 bw0-9 rx0-3 rw10 by4 gy0-3 gx0-3 gw10 bz0 gz0-3 bx0-4 bw10 by0-3 ry0-3 bz1 "
     "bz2 rz0-3 bz4 bz3"},
    {14, 5, 2, 9, {5, 5, 5}, true,
     "rw0-8 by4 gw0-8 gy4 bw0-8 bz4 rx0-4 gz4 gy0-3 gx0-4 bz0 gz0-3 bx0-4 bz1 by0-3 ry0-4 bz2 "
     "rz0-4 bz3"},
    {18, 5, 2, 8, {6, 5, 5}, true,
     "rw0-7 gz4 by4 gw0-7 bz2 gy4 bw0-7 bz3 bz4 rx0-5 gy0-3 gx0-4 bz0 gz0-3 bx0-4 bz1 by0-3 "
     "ry0-5 rz0-5"},
    {22, 5, 2, 8, {5, 6, 5}, true,
     "rw0-7 bz0 by4 gw0-7 gy5 gy4 bw0-7 gz5 bz4 rx0-4 gz4 gy0-3 gx0-5 gz0-3 bx0-4 bz1 by0-3 "
     "ry0-4 bz2 rz0-4 bz3"},
    {26, 5, 2, 8, {5, 5, 6}, true,
     "rw0-7 bz1 by4 gw0-7 by5 gy4 bw0-7 bz5 bz4 rx0-4 gz4 gy0-3 gx0-4 bz0 gz0-3 bx0-5 by0-3 "
     "ry0-4 bz2 rz0-4 bz3"},
    {30, 5, 2, 6, {6, 6, 6}, false,
     "rw0-5 gz4 bz0 bz1 by4 gw0-5 gy5 by5 bz2 gy4 bw0-5 gz5 bz3 bz5 bz4 rx0-5 gy0-3 gx0-5 gz0-3 "
     "bx0-5 by0-3 ry0-5 rz0-5"},
    {3, 5, 1, 10, {10, 10, 10}, false, "rw0-9 gw0-9 bw0-9 rx0-9 gx0-9 bx0-9"},
    {7, 5, 1, 11, {9, 9, 9}, true, "rw0-9 gw0-9 bw0-9 rx0-8 rw10 gx0-8 gw10 bx0-8 bw10"},
    {11, 5, 1, 12, {8, 8, 8}, true, "rw0-9 gw0-9 bw0-9 rx0-7 rw11-10 gx0-7 gw11-10 bx0-7 bw11-10"},
    {15, 5, 1, 16, {4, 4, 4}, true, "rw0-9 gw0-9 bw0-9 rx0-3 rw15-10 gx0-3 gw15-10 bx0-3 bw15-10"},
};
// clang-format on

// The 32 two-region partitions (the first 32 of BC7's two-subset table): bit t set when texel t
// (row-major) is in the second region; and the second region's anchor texel.
constexpr std::uint16_t kPartitions[32] = {
    0xCCCC, 0x8888, 0xEEEE, 0xECC8, 0xC880, 0xFEEC, 0xFEC8, 0xEC80, 0xC800, 0xFFEC, 0xFE80,
    0xE800, 0xFFE8, 0xFF00, 0xFFF0, 0xF000, 0xF710, 0x008E, 0x7100, 0x08CE, 0x008C, 0x7310,
    0x3100, 0x8CCE, 0x088C, 0x3110, 0x6666, 0x366C, 0x17E8, 0x0FF0, 0x718E, 0x399C};
constexpr std::uint8_t kAnchor2[32] = {15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15,
                                       15, 15, 15, 15, 15, 15, 2,  8,  2,  2,  8,
                                       8,  15, 2,  8,  2,  2,  8,  8,  2,  2};

constexpr int kWeights3[8] = {0, 9, 18, 27, 37, 46, 55, 64};
constexpr int kWeights4[16] = {0, 4, 9, 13, 17, 21, 26, 30, 34, 38, 43, 47, 51, 55, 60, 64};

// Each mode's layout parsed into one HeaderBit per stored bit.
struct ParsedModes {
  std::vector<HeaderBit> bits[14];
  ParsedModes() {
    for (int m = 0; m < 14; ++m) {
      std::string_view s = kModes[m].layout;
      while (!s.empty()) {
        const std::size_t end = std::min(s.find(' '), s.size());
        const std::string_view tok = s.substr(0, end);
        s.remove_prefix(std::min(end + 1, s.size()));
        const std::uint8_t channel = tok[0] == 'r' ? 0 : tok[0] == 'g' ? 1 : 2;
        const auto endpoint = static_cast<std::uint8_t>(tok[1] - 'w');
        const std::string_view range = tok.substr(2);
        const std::size_t dash = range.find('-');
        const int from = std::stoi(std::string(range.substr(0, dash)));
        const int to =
            dash == std::string_view::npos ? from : std::stoi(std::string(range.substr(dash + 1)));
        const int step = to >= from ? 1 : -1;
        for (int b = from;; b += step) {
          bits[m].push_back({endpoint, channel, static_cast<std::uint8_t>(b)});
          if (b == to) break;
        }
      }
    }
  }
};

const ParsedModes& Parsed() {
  static const ParsedModes p;
  return p;
}

class BitReader {
 public:
  explicit BitReader(const Block& b) : b_(b) {}
  int Read(int n) {
    int v = 0;
    for (int i = 0; i < n; ++i, ++pos_) v |= ((b_[pos_ >> 3] >> (pos_ & 7)) & 1) << i;
    return v;
  }

 private:
  const Block& b_;
  int pos_ = 0;
};

class BitWriter {
 public:
  explicit BitWriter(Block& b) : b_(b) { b_.fill(0); }
  void Write(int v, int n) {
    for (int i = 0; i < n; ++i, ++pos_)
      b_[pos_ >> 3] = static_cast<std::uint8_t>(b_[pos_ >> 3] | (((v >> i) & 1) << (pos_ & 7)));
  }
  int pos() const { return pos_; }

 private:
  Block& b_;
  int pos_ = 0;
};

// A quantised endpoint value of `bits` bits to the 16-bit interpolation domain.
int Unquantize(int q, int bits) {
  if (bits >= 15) return q;
  if (q == 0) return 0;
  if (q == (1 << bits) - 1) return 0xFFFF;
  return ((q << 16) + 0x8000) >> bits;
}

// The decoded half bits of interpolating unquantised endpoints a, b with weight w (of 64).
int Interpolate(int a, int b, int w) { return (((a * (64 - w) + b * w + 32) >> 6) * 31) >> 6; }

int SignExtend(int v, int bits) {
  const int m = 1 << (bits - 1);
  return ((v & ((1 << bits) - 1)) ^ m) - m;
}

// Endpoints of a block: [region][0 or 1][channel], quantised to the mode's precision.
using Endpoints = std::array<std::array<std::array<int, 3>, 2>, 2>;

bool IsAnchor(int regions, int partition, int t) {
  return t == 0 || (regions == 2 && t == kAnchor2[partition]);
}

int RegionOf(int regions, int partition, int t) {
  return regions == 2 ? (kPartitions[partition] >> t) & 1 : 0;
}

// --- encoder ---

// A block's target: the values themselves (what candidates are scored against) and the half bits
// of every channel (the domain BC6H interpolates in, close to the logarithm of the value, where
// endpoints are fitted), as h (decoded domain) and u (the unquantised endpoint domain,
// h = floor(u * 31 / 64)).
struct Target {
  double v[16][3];
  double h[16][3];
  double u[16][3];
};

// Quantises a value of the unquantised domain to `bits`: the code whose unquantised value is
// nearest.
int Quantize(double u, int bits) {
  const int max = (1 << bits) - 1;
  const int guess = static_cast<int>(std::lround(u * (1 << bits) / 65536.0 - 0.5));
  int best = 0;
  double best_d = std::numeric_limits<double>::max();
  for (int q = std::max(0, guess - 1); q <= std::min(max, guess + 1); ++q) {
    const double d = std::abs(Unquantize(q, bits) - u);
    if (d < best_d) {
      best_d = d;
      best = q;
    }
  }
  return best;
}

// The principal axis fit of the texels of `region`: endpoints along the axis through their mean
// from the lowest to the highest projection. Returns the squared distance of the texels from
// the axis (what the partition search ranks by).
double FitAxis(const Target& t, std::uint16_t mask, double e0[3], double e1[3]) {
  double mean[3] = {0, 0, 0};
  int n = 0;
  for (int i = 0; i < 16; ++i) {
    if (!((mask >> i) & 1)) continue;
    for (int c = 0; c < 3; ++c) mean[c] += t.u[i][c];
    ++n;
  }
  for (double& m : mean) m /= n;
  double cov[3][3] = {};
  for (int i = 0; i < 16; ++i) {
    if (!((mask >> i) & 1)) continue;
    double d[3];
    for (int c = 0; c < 3; ++c) d[c] = t.u[i][c] - mean[c];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) cov[a][b] += d[a] * d[b];
  }
  // Power iteration from the largest diagonal direction.
  double axis[3] = {0, 0, 0};
  int start = 0;
  for (int c = 1; c < 3; ++c)
    if (cov[c][c] > cov[start][start]) start = c;
  for (int c = 0; c < 3; ++c) axis[c] = cov[start][c];
  double norm = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  if (norm <= 0) {
    for (int c = 0; c < 3; ++c) e0[c] = e1[c] = mean[c];
    return 0;
  }
  for (int it = 0; it < 8; ++it) {
    double next[3];
    for (int a = 0; a < 3; ++a)
      next[a] = cov[a][0] * axis[0] + cov[a][1] * axis[1] + cov[a][2] * axis[2];
    norm = std::sqrt(next[0] * next[0] + next[1] * next[1] + next[2] * next[2]);
    if (norm <= 0) break;
    for (int c = 0; c < 3; ++c) axis[c] = next[c] / norm;
  }
  double lo = std::numeric_limits<double>::max(), hi = -lo, residual = 0;
  for (int i = 0; i < 16; ++i) {
    if (!((mask >> i) & 1)) continue;
    double d[3], p = 0;
    for (int c = 0; c < 3; ++c) {
      d[c] = t.u[i][c] - mean[c];
      p += d[c] * axis[c];
    }
    lo = std::min(lo, p);
    hi = std::max(hi, p);
    residual += d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - p * p;
  }
  for (int c = 0; c < 3; ++c) {
    e0[c] = std::clamp(mean[c] + lo * axis[c], 0.0, 65535.0);
    e1[c] = std::clamp(mean[c] + hi * axis[c], 0.0, 65535.0);
  }
  return std::max(0.0, residual);
}

// One candidate: a mode, a partition, its quantised endpoints and indices.
struct Candidate {
  int mode = 0;
  int partition = 0;
  Endpoints q{};
  int index[16] = {};
  double error = std::numeric_limits<double>::max();
};

// The value of decoded half bits.
double HalfToDouble(int bits) {
  Imath::half v;
  v.setBits(static_cast<std::uint16_t>(bits));
  return static_cast<float>(v);
}

// Picks every texel's index for the quantised endpoints; returns the squared error of the decoded
// values (the manifest's rel_rms is this error, weighted by solid angle, over the values' energy).
double ChooseIndices(const Target& t, Candidate& c) {
  const Mode& m = kModes[c.mode];
  const int levels = m.regions == 2 ? 8 : 16;
  const int* w = m.regions == 2 ? kWeights3 : kWeights4;
  int un[2][2][3];
  for (int r = 0; r < m.regions; ++r)
    for (int e = 0; e < 2; ++e)
      for (int ch = 0; ch < 3; ++ch) un[r][e][ch] = Unquantize(c.q[r][e][ch], m.bits);
  double total = 0;
  for (int i = 0; i < 16; ++i) {
    const int r = RegionOf(m.regions, c.partition, i);
    // The texel's projection on the segment gives the nearest weight; the exact decoded values
    // of it and its two neighbours decide.
    double num = 0, den = 0;
    for (int ch = 0; ch < 3; ++ch) {
      const double d = un[r][1][ch] - un[r][0][ch];
      num += (t.u[i][ch] - un[r][0][ch]) * d;
      den += d * d;
    }
    const double s = den > 0 ? std::clamp(num / den, 0.0, 1.0) * 64.0 : 0.0;
    int near = 0;
    while (near + 1 < levels && w[near + 1] <= s) ++near;
    double best = std::numeric_limits<double>::max();
    int best_k = 0;
    for (int k = std::max(0, near - 1); k <= std::min(levels - 1, near + 2); ++k) {
      double e = 0;
      for (int ch = 0; ch < 3; ++ch) {
        const double d = HalfToDouble(Interpolate(un[r][0][ch], un[r][1][ch], w[k])) - t.v[i][ch];
        e += d * d;
      }
      if (e < best) {
        best = e;
        best_k = k;
      }
    }
    c.index[i] = best_k;
    total += best;
  }
  return total;
}

// Least squares endpoints of `region` for the chosen indices (in the unquantised domain).
bool RefitRegion(const Target& t, const Candidate& c, int region, double e0[3], double e1[3]) {
  const Mode& m = kModes[c.mode];
  const int* w = m.regions == 2 ? kWeights3 : kWeights4;
  double aa = 0, ab = 0, bb = 0, ax[3] = {0, 0, 0}, bx[3] = {0, 0, 0};
  for (int i = 0; i < 16; ++i) {
    if (RegionOf(m.regions, c.partition, i) != region) continue;
    const double s = w[c.index[i]] / 64.0;
    aa += (1 - s) * (1 - s);
    ab += (1 - s) * s;
    bb += s * s;
    for (int ch = 0; ch < 3; ++ch) {
      ax[ch] += (1 - s) * t.u[i][ch];
      bx[ch] += s * t.u[i][ch];
    }
  }
  const double det = aa * bb - ab * ab;
  if (std::abs(det) < 1e-9) return false;
  for (int ch = 0; ch < 3; ++ch) {
    e0[ch] = std::clamp((bb * ax[ch] - ab * bx[ch]) / det, 0.0, 65535.0);
    e1[ch] = std::clamp((aa * bx[ch] - ab * ax[ch]) / det, 0.0, 65535.0);
  }
  return true;
}

// Makes every anchor index's top bit 0 by swapping its region's endpoints (the weights are
// symmetric, w[levels - 1 - k] = 64 - w[k], so the decoded values do not change), then checks
// that a transformed mode's differences fit their bits.
bool Finalize(Candidate& c) {
  const Mode& m = kModes[c.mode];
  const int levels = m.regions == 2 ? 8 : 16;
  for (int r = 0; r < m.regions; ++r) {
    const int anchor = r == 0 ? 0 : kAnchor2[c.partition];
    if (c.index[anchor] < levels / 2) continue;
    std::swap(c.q[r][0], c.q[r][1]);
    for (int i = 0; i < 16; ++i)
      if (RegionOf(m.regions, c.partition, i) == r) c.index[i] = levels - 1 - c.index[i];
  }
  if (!m.transformed) return true;
  for (int e = 1; e < 2 * m.regions; ++e) {
    for (int ch = 0; ch < 3; ++ch) {
      const int d = c.q[e / 2][e % 2][ch] - c.q[0][0][ch];
      if (d < -(1 << (m.delta[ch] - 1)) || d > (1 << (m.delta[ch] - 1)) - 1) return false;
    }
  }
  return true;
}

Block Pack(const Candidate& c) {
  const Mode& m = kModes[c.mode];
  Block b;
  BitWriter w(b);
  w.Write(m.code, m.code_bits);
  for (const HeaderBit& hb : Parsed().bits[c.mode]) {
    int v = c.q[hb.endpoint / 2][hb.endpoint % 2][hb.channel];
    if (m.transformed && hb.endpoint != 0) v -= c.q[0][0][hb.channel];
    w.Write(v >> hb.bit, 1);
  }
  if (m.regions == 2) w.Write(c.partition, 5);
  const int ib = m.regions == 2 ? 3 : 4;
  for (int i = 0; i < 16; ++i)
    w.Write(c.index[i], IsAnchor(m.regions, c.partition, i) ? ib - 1 : ib);
  return b;
}

// Fits, quantises and refines one mode for one partition: the principal-axis endpoints, then
// two rounds of least squares on the chosen indices; the best of the rounds is kept.
void TryMode(const Target& t, int mode, int partition, const double axis[2][2][3],
             Candidate& best) {
  const Mode& m = kModes[mode];
  Candidate c;
  c.mode = mode;
  c.partition = partition;
  double ends[2][2][3];
  std::memcpy(ends, axis, sizeof ends);
  for (int round = 0; round < 3; ++round) {
    for (int r = 0; r < m.regions; ++r)
      for (int e = 0; e < 2; ++e)
        for (int ch = 0; ch < 3; ++ch) c.q[r][e][ch] = Quantize(ends[r][e][ch], m.bits);
    const double err = ChooseIndices(t, c);
    Candidate f = c;
    if (err < best.error && Finalize(f)) {
      f.error = err;
      best = f;
    }
    if (round == 2) break;
    for (int r = 0; r < m.regions; ++r) {
      if (!RefitRegion(t, c, r, ends[r][0], ends[r][1])) break;
    }
  }
}

// The 16 texels as the encoder fits them.
Target MakeTarget(std::span<const float, 48> rgb) {
  Target t;
  for (int i = 0; i < 16; ++i) {
    for (int c = 0; c < 3; ++c) {
      float v = rgb[3 * i + c];
      if (!(v > 0)) v = 0;  // negative and NaN
      v = std::min(v, 65504.0f);
      t.v[i][c] = Imath::half(v);  // the half value (no finer value can be decoded)
      t.h[i][c] = Imath::half(v).bits();
      // The middle of the unquantised values that decode to h (h = floor(u * 31 / 64)).
      t.u[i][c] = (t.h[i][c] + 0.5) * 64.0 / 31.0;
    }
  }
  return t;
}

// The one-region modes (kModes[first_mode] ... kModes[last_mode], 10 to 13 = modes 11-14) on
// the principal axis of all 16 texels, into `best`.
void TryOneRegionModes(const Target& t, int first_mode, int last_mode, Candidate& best) {
  double axis[2][2][3] = {};
  FitAxis(t, 0xFFFF, axis[0][0], axis[0][1]);
  for (int mode = first_mode; mode <= last_mode; ++mode) TryMode(t, mode, 0, axis, best);
}

}  // namespace

Block EncodeBlockInOneRegionMode(std::span<const float, 48> rgb, int mode) {
  const int m = std::clamp(mode, 11, 14) - 1;
  Candidate best;
  TryOneRegionModes(MakeTarget(rgb), m, m, best);
  return Pack(best);
}

Block EncodeBlock(std::span<const float, 48> rgb) {
  const Target t = MakeTarget(rgb);
  Candidate best;
  TryOneRegionModes(t, 10, 13, best);
  if (best.error == 0) return Pack(best);
  // Two regions: the partitions ranked by their texels' squared distance from each region's
  // axis; the four nearest get every two-region mode.
  struct Ranked {
    double residual;
    int partition;
    double ends[2][2][3];
  };
  Ranked ranked[32];
  for (int p = 0; p < 32; ++p) {
    ranked[p].partition = p;
    const std::uint16_t second = kPartitions[p];
    ranked[p].residual = FitAxis(t, static_cast<std::uint16_t>(~second), ranked[p].ends[0][0],
                                 ranked[p].ends[0][1]) +
                         FitAxis(t, second, ranked[p].ends[1][0], ranked[p].ends[1][1]);
  }
  constexpr int kPartitionsTried = 4;
  std::partial_sort(ranked, ranked + kPartitionsTried, ranked + 32,
                    [](const Ranked& a, const Ranked& b) { return a.residual < b.residual; });
  for (int k = 0; k < kPartitionsTried; ++k)
    for (int mode = 0; mode < 10; ++mode)
      TryMode(t, mode, ranked[k].partition, ranked[k].ends, best);
  return Pack(best);
}

void DecodeBlock(const Block& block, std::span<float, 48> rgb, std::uint16_t* half_bits) {
  BitReader r(block);
  int code = r.Read(2);
  int code_bits = 2;
  if (code >= 2) {
    code |= r.Read(3) << 2;
    code_bits = 5;
  }
  int mode = -1;
  for (int m = 0; m < 14; ++m)
    if (kModes[m].code == code && kModes[m].code_bits == code_bits) mode = m;
  if (mode < 0) {  // reserved: every texel decodes to 0
    std::fill(rgb.begin(), rgb.end(), 0.0f);
    if (half_bits) std::fill(half_bits, half_bits + 48, std::uint16_t{0});
    return;
  }
  const Mode& m = kModes[mode];
  int q[4][3] = {};
  for (const HeaderBit& hb : Parsed().bits[mode]) q[hb.endpoint][hb.channel] |= r.Read(1) << hb.bit;
  const int mask = (1 << m.bits) - 1;
  if (m.transformed) {
    for (int e = 1; e < 2 * m.regions; ++e)
      for (int c = 0; c < 3; ++c) q[e][c] = (q[0][c] + SignExtend(q[e][c], m.delta[c])) & mask;
  }
  int un[4][3];
  for (int e = 0; e < 4; ++e)
    for (int c = 0; c < 3; ++c) un[e][c] = Unquantize(q[e][c], m.bits);
  const int partition = m.regions == 2 ? r.Read(5) : 0;
  const int ib = m.regions == 2 ? 3 : 4;
  const int* w = m.regions == 2 ? kWeights3 : kWeights4;
  for (int i = 0; i < 16; ++i) {
    const int index = r.Read(IsAnchor(m.regions, partition, i) ? ib - 1 : ib);
    const int reg = RegionOf(m.regions, partition, i);
    for (int c = 0; c < 3; ++c) {
      const auto h =
          static_cast<std::uint16_t>(Interpolate(un[2 * reg][c], un[2 * reg + 1][c], w[index]));
      if (half_bits) half_bits[3 * i + c] = h;
      Imath::half v;
      v.setBits(h);
      rgb[3 * i + c] = static_cast<float>(v);
    }
  }
}

void EncodeImage(const float* rgb, int size, std::uint8_t* out) {
  const int blocks = (size + 3) / 4;
  float texels[48];
  for (int by = 0; by < blocks; ++by) {
    for (int bx = 0; bx < blocks; ++bx) {
      for (int y = 0; y < 4; ++y) {
        for (int x = 0; x < 4; ++x) {
          const int sx = std::min(4 * bx + x, size - 1), sy = std::min(4 * by + y, size - 1);
          const float* p = rgb + 3 * (static_cast<std::size_t>(sy) * size + sx);
          std::copy(p, p + 3, texels + 3 * (4 * y + x));
        }
      }
      const Block b = EncodeBlock(std::span<const float, 48>(texels, 48));
      std::memcpy(out + 16 * (static_cast<std::size_t>(by) * blocks + bx), b.data(), 16);
    }
  }
}

void DecodeImage(const std::uint8_t* blocks, int size, float* rgb) {
  const int n = (size + 3) / 4;
  float texels[48];
  for (int by = 0; by < n; ++by) {
    for (int bx = 0; bx < n; ++bx) {
      Block b;
      std::memcpy(b.data(), blocks + 16 * (static_cast<std::size_t>(by) * n + bx), 16);
      DecodeBlock(b, std::span<float, 48>(texels, 48));
      for (int y = 0; y < 4 && 4 * by + y < size; ++y) {
        for (int x = 0; x < 4 && 4 * bx + x < size; ++x) {
          float* d = rgb + 3 * (static_cast<std::size_t>(4 * by + y) * size + 4 * bx + x);
          std::copy(texels + 3 * (4 * y + x), texels + 3 * (4 * y + x) + 3, d);
        }
      }
    }
  }
}

void EncodeCube(const CubeMap& cube, std::uint8_t* out, CubeMap& decoded) {
  decoded = CubeMap(cube.size);
  const std::size_t face_texels = static_cast<std::size_t>(cube.size) * cube.size;
  for (int f = 0; f < kFaceCount; ++f) {
    std::uint8_t* blocks = out + f * FaceBytes(cube.size);
    EncodeImage(&cube.texels[f * face_texels * 3], cube.size, blocks);
    DecodeImage(blocks, cube.size, &decoded.texels[f * face_texels * 3]);
  }
}

}  // namespace probebake::engine::bc6h
