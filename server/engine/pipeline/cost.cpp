#include "engine/pipeline/cost.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "engine/base/errors.h"
#include "engine/planner/plan.h"

namespace probebake::engine {

namespace {

// Per-texel resident bytes (file comment), measured with peak RSS of `probebaked bake` on
// tests/data/sunset.exr (tests/integration/cost_test.cpp holds the measured jobs) and rounded up.
constexpr double kCubeBytesPerTexel = 12.0;        // RGB float
constexpr double kReferenceBytesPerTexel = 56.0;   // 7 doubles (reference.h SourceTexels)
constexpr double kDeviceBytesPerTexel = 112.0;     // measured 94-106 at face 1024 and 2048
constexpr double kOutputBytesPerTexel = 44.0;      // measured 35 (float cube + EXR staging)
constexpr double kContainerBytesPerTexel = 16.0;   // RGBA32F, the widest container texel
constexpr double kGgxGatherBytesPerTexel = 240.0;  // measured 205 (node lists, raw sums)
// The irradiance gather: a fixed part (the cosine moments and the plan's per-face work) and a
// per-output-texel part; measured 175 MiB at size 256, 1.0 GiB at 1024.
constexpr double kCosineGatherBaseBytes = 160.0 * (1 << 20);
constexpr double kCosineGatherBytesPerTexel = 170.0;
constexpr double kShDeviceBytesPerTexel = 28.0;       // 7 floats per source texel
constexpr std::int64_t kPreviewBytes = std::int64_t{96} << 20;

// Work rates of the reference machine.
constexpr double kBruteForcePairsPerSecond = 8.0e9;  // OpenCL float32 brute force
constexpr double kIrradianceGatherBaseSeconds = 3.0;  // measured 2.4 s at size 256, 4.4 s at 1024
constexpr double kIrradianceGatherSecondsPerTexel = 5.0e-7;
constexpr double kLatLongTapSeconds = 4.0e-8;                // one bilinear sub-texel tap
constexpr double kDeviceSourceSecondsPerTexel = 5.0e-7;      // pyramid build, measured 3.8e-7
constexpr double kShSecondsPerTexelTerm = 2.0e-9;            // per source texel per coefficient
constexpr double kEncodeBytesPerSecond = 2.5e7;              // EXR ZIP encoding, one thread
constexpr double kBoxSecondsPerTexel = 5.0e-8;               // box / gaussian: per source texel
constexpr double kPreviewSeconds = 5.0;
// The compressed texel formats of the KTX2 and DDS containers, one thread (docs/containers.md,
// "Cost"): the BC6H encoder (measured 1.1e5 - 1.7e5 texels/s on tests/data/sunset.exr's chain)
// and libastcenc's "medium" ASTC 4x4 HDR preset (measured 4.6e5 - 6.2e5 on an idle machine,
// half that under load), rounded down.
constexpr double kBc6hTexelsPerSecond = 1.0e5;
constexpr double kAstcTexelsPerSecond = 2.5e5;
constexpr double kZstdBytesPerSecond = 2.0e7;  // KTX2 zstd level 3 (measured 2e7 - 4e7)

double CubeTexels(int size) { return 6.0 * static_cast<double>(size) * size; }

// A gather's work at error budget `tolerance` relative to the default budget's, which the rates
// above were measured at: the bench's whole bakes took 1.7x at 3e-4 and 3.1x at 1e-4 (docs/
// opencl.md, "Benchmark"), sqrt(1e-3 / tolerance); larger budgets are charged as the default. A
// retry plan (rare, error_estimate.h kBudgetAttempts) is bounded by the job's wall time limit.
double BudgetWorkFactor(double tolerance) {
  return std::max(1.0, std::sqrt(kDefaultSpecularTolerance / tolerance));
}

class Estimate {
 public:
  Estimate(const ProbeShape& shape, bool opencl) : shape_(shape), opencl_(opencl) {}

  void Add(std::string field, double bytes, double seconds) {
    for (CostItem& item : items_) {
      if (item.field == field) {
        item.bytes += static_cast<std::int64_t>(bytes);
        item.seconds += seconds;
        return;
      }
    }
    items_.push_back({std::move(field), static_cast<std::int64_t>(bytes), seconds});
  }

  // One ordinary job, resolved against the probe; `prefix` names the scene's fields.
  void AddJob(const Job& job, const std::string& prefix) {
    const double source = CubeTexels(shape_.face_size);
    bool filtered = false;
    if (job.specular) {
      for (const SpecularLevelJob& l : job.specular->levels)
        filtered |= l.kernel.type != LevelKernel::Type::kMirror;
    }
    const bool reference = (job.irradiance && job.irradiance->profile == Profile::kReference) ||
                           (job.specular && filtered && job.specular->profile == Profile::kReference) ||
                           (job.sh && !opencl_);
    const bool device =
        opencl_ && (job.sh || (job.irradiance && NeedsOpenCl(job.irradiance->profile)) ||
                    (job.specular && filtered && NeedsOpenCl(job.specular->profile)));
    // A scene's sub-bakes each build their own source copies, one after the other.
    double source_bytes = 0.0;
    if (reference) source_bytes += source * kReferenceBytesPerTexel;
    if (device) source_bytes += source * kDeviceBytesPerTexel;
    source_peak_ = std::max(source_peak_, source_bytes);
    if (device) Add(prefix + "input.face_size", 0.0, source * kDeviceSourceSecondsPerTexel);

    if (job.irradiance) {
      const std::string field = prefix + "irradiance.size";
      const double out = CubeTexels(job.irradiance->size);
      Output(field, out);
      if (job.irradiance->profile == Profile::kHierarchical) {
        Transient(field, kCosineGatherBaseBytes + out * kCosineGatherBytesPerTexel);
        Add(field, 0.0,
            kIrradianceGatherBaseSeconds + out * kIrradianceGatherSecondsPerTexel *
                                               BudgetWorkFactor(job.irradiance->tolerance.value_or(
                                                   kDefaultIrradianceTolerance)));
      } else {
        AddPairs(field, job.irradiance->profile, out, source);
      }
    }
    if (job.sh) {
      const std::string field = prefix + "sh.order";
      const double terms = ShCount(job.sh->order);
      if (device) Transient(field, source * kShDeviceBytesPerTexel);
      Add(field, 0.0, source * terms * kShSecondsPerTexelTerm * (device ? 1.0 : 8.0));
    }
    if (job.specular) {
      for (std::size_t i = 0; i < job.specular->levels.size(); ++i) {
        const SpecularLevelJob& level = job.specular->levels[i];
        const std::string field = prefix + "specular.levels[" + std::to_string(i) + "].size";
        const double out = CubeTexels(level.size.value_or(shape_.face_size));
        Output(field, out);
        if (level.kernel.type == LevelKernel::Type::kMirror) continue;
        switch (job.specular->profile) {
          case Profile::kHierarchical:
          case Profile::kPhong:
          case Profile::kBentPhong:
            Transient(field, out * kGgxGatherBytesPerTexel);
            Add(field, 0.0,
                out * kGatherSecondsPerTexel *
                    BudgetWorkFactor(job.specular->tolerance.value_or(kDefaultSpecularTolerance)));
            break;
          case Profile::kBox:
          case Profile::kGaussian:
            Add(field, 0.0, source * kBoxSecondsPerTexel);
            break;
          default:
            AddPairs(field, job.specular->profile, out, source);
            break;
        }
      }
    }
  }

  // The texels of the cube files: the irradiance map and the specular levels, or with mip_chain
  // "resample" the chain they make, 6 max(1, S0 >> i)^2 for mip i (docs/containers.md, "Cost").
  static double CubeFileTexels(const Job& job, int face_size) {
    double texels = job.irradiance ? CubeTexels(job.irradiance->size) : 0.0;
    if (!job.specular || job.specular->levels.empty()) return texels;
    const std::vector<SpecularLevelJob>& levels = job.specular->levels;
    const int s0 = levels[0].size.value_or(face_size);
    const bool resample = job.outputs->mip_chain == MipChain::kResample;
    for (std::size_t i = 0; i < levels.size(); ++i) {
      texels += resample ? CubeTexels(std::max(1, s0 >> i))
                         : CubeTexels(levels[i].size.value_or(face_size));
    }
    return texels;
  }

  void AddContainers(const Job& job) {
    const OutputsJob& outputs = *job.outputs;
    const double texels = CubeFileTexels(job, shape_.face_size);
    int repacks = 0;
    for (Container c : outputs.containers) repacks += c == Container::kShJson ? 0 : 1;
    double encode_seconds = 0.0;
    const auto rate = [](Ktx2Format f) {
      return f == Ktx2Format::kBc6h         ? kBc6hTexelsPerSecond
             : f == Ktx2Format::kAstc4x4Hdr ? kAstcTexelsPerSecond
                                            : 0.0;
    };
    if (outputs.Has(Container::kKtx2) && rate(outputs.ktx2_format) > 0)
      encode_seconds += texels / rate(outputs.ktx2_format);
    // KTX2 and DDS in one format share one encode (containers.cpp WriteContainers).
    const bool shared = outputs.Has(Container::kKtx2) && outputs.Has(Container::kDds) &&
                        outputs.ktx2_format == outputs.dds_format;
    if (outputs.Has(Container::kDds) && rate(outputs.dds_format) > 0 && !shared)
      encode_seconds += texels / rate(outputs.dds_format);
    if (outputs.Has(Container::kKtx2) &&
        outputs.ktx2_supercompression == Ktx2Supercompression::kZstd)
      encode_seconds += texels * kContainerBytesPerTexel / kZstdBytesPerSecond;
    if (repacks > 0) {
      Add("outputs.containers", texels * kContainerBytesPerTexel * repacks,
          texels * kContainerBytesPerTexel * repacks / kEncodeBytesPerSecond + encode_seconds);
    }
    // While a KTX2 or DDS file is written: its encoded mips (at most kContainerBytesPerTexel), the
    // decoded copy of one mip (kCubeBytesPerTexel, at most the chain) and, when KTX2 and DDS share
    // one encode, the KTX2 files' encoded mips kept for DDS. The file's bytes are the item above.
    if (outputs.Has(Container::kKtx2) || outputs.Has(Container::kDds)) {
      Transient("outputs.containers",
                texels * ((shared ? 2.0 : 1.0) * kContainerBytesPerTexel + kCubeBytesPerTexel));
    }
    // An oriented copy of every output cube for the cube containers.
    if (outputs.orientation != Orientation::kCanonical || outputs.mirror != MirrorAxis::kNone)
      Add("outputs.orientation", texels * kContainerBytesPerTexel, 0.0);
    // Image outputs: per (encoding, layout) the image's pixels (a 2-D layout has 8/6 or 4/6 of
    // the cube's texels), each held as float, decoded and encoded bytes, and for 2-D layouts
    // sampled once and read back twice at the cube's texels (three passes).
    double images = 0.0;
    for (ImageLayout l : outputs.image_layouts) {
      const double area = l == ImageLayout::kEquirect     ? 8.0 / 6.0
                          : l == ImageLayout::kOctahedral ? 4.0 / 6.0
                                                          : 1.0;
      images += static_cast<double>(outputs.image_encodings.size()) *
                (l == ImageLayout::kCube ? 1.0 : 3.0 * area);
    }
    if (images > 0.0) {
      Add("outputs.image_encodings", output_texels_ * kContainerBytesPerTexel * images,
          output_texels_ * kContainerBytesPerTexel * images / kEncodeBytesPerSecond);
    }
  }

  JobCost Finish(const Job& job) {
    const double source = CubeTexels(shape_.face_size);
    const double pixels = static_cast<double>(shape_.width) * shape_.height * shape_.files;
    double load_seconds = 0.0;
    if (shape_.layout == Layout::kLatLong) {
      // LatLongToCube: k x k taps per texel, k = max(2, ceil(2 texel angle / pixel angle)).
      const double texel_angle = std::numbers::pi / 2.0 / shape_.face_size;
      const double pixel_angle = std::numbers::pi / shape_.height;
      const double k = std::max(2.0, std::ceil(2.0 * texel_angle / pixel_angle));
      load_seconds = source * k * k * kLatLongTapSeconds;
    }
    // The decoded image and, for a cube input reduced to face_size, the native cube.
    double input_bytes = pixels * (4.0 * shape_.channels + kCubeBytesPerTexel);
    if (shape_.layout != Layout::kLatLong && shape_.native_face != shape_.face_size)
      input_bytes += CubeTexels(shape_.native_face) * kCubeBytesPerTexel;
    input_bytes += source * kCubeBytesPerTexel + source_peak_;
    Add("input.face_size", input_bytes, load_seconds);
    if (job.preview) Add("preview", static_cast<double>(kPreviewBytes), kPreviewSeconds);
    // Transients live for one stage at a time: only the largest is part of the peak.
    if (transient_peak_ > 0.0) Add(transient_field_, transient_peak_, 0.0);
    JobCost cost;
    cost.face_size = shape_.face_size;
    double bytes = 0.0;
    for (const CostItem& item : items_) {
      cost.work_seconds += item.seconds;
      bytes += static_cast<double>(item.bytes);
    }
    cost.peak_bytes = static_cast<std::int64_t>(std::min(bytes, 9.0e18));
    cost.items = std::move(items_);
    return cost;
  }

 private:
  // The brute-force profiles: every output texel times every source texel, on OpenCL in float32
  // (brute_force) or on the CPU in float64 (reference).
  void AddPairs(const std::string& field, Profile profile, double out, double source) {
    const double rate =
        profile == Profile::kBruteForce ? kBruteForcePairsPerSecond : kReferencePairsPerSecond;
    Add(field, 0.0, out * source / rate);
  }

  void Output(const std::string& field, double texels) {
    output_texels_ += texels;
    Add(field, texels * kOutputBytesPerTexel, texels * kCubeBytesPerTexel / kEncodeBytesPerSecond);
  }
  void Transient(const std::string& field, double bytes) {
    if (bytes > transient_peak_) {
      transient_peak_ = bytes;
      transient_field_ = field;
    }
  }

  const ProbeShape shape_;
  const bool opencl_;
  std::vector<CostItem> items_;
  double source_peak_ = 0.0;
  double transient_peak_ = 0.0;
  std::string transient_field_;
  double output_texels_ = 0.0;
};

std::string GiB(double bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f GiB", bytes / double(std::int64_t{1} << 30));
  return text;
}

}  // namespace

JobCost EstimateJobCost(const Job& job, const ProbeShape& shape, bool opencl) {
  Estimate e(shape, opencl);
  if (job.scene) {
    const ScenePlan plan = PlanScene(*job.scene, shape.face_size, job.pixel, opencl);
    for (Job sub : ExpandPlan(plan, job)) {
      Resolve(sub, shape.face_size, opencl);
      e.AddJob(sub, "scene: ");
    }
    for (const PlannedLut& lut : plan.luts) e.Add("scene: " + lut.model, static_cast<double>(lut.bytes), lut.estimated_ms / 1e3);
  }
  // The containers are written from the resolved levels (a scene's outputs write no cube file).
  Job resolved = job;
  if (!job.scene) {
    Resolve(resolved, shape.face_size, opencl);
    e.AddJob(resolved, "");
  }
  if (job.outputs) e.AddContainers(resolved);
  return e.Finish(job);
}

void CheckJobCost(const JobCost& cost, const CostLimits& limits) {
  const auto largest = [&](auto member) {
    const CostItem* top = &cost.items.front();
    for (const CostItem& item : cost.items)
      if (item.*member > top->*member) top = &item;
    return top->field;
  };
  if (limits.max_job_bytes > 0 && cost.peak_bytes > limits.max_job_bytes) {
    throw EngineError(ErrorCode::kLimitExceeded,
                      largest(&CostItem::bytes) + ": the job needs an estimated " +
                          GiB(static_cast<double>(cost.peak_bytes)) + " of memory (face size " +
                          std::to_string(cost.face_size) + "), over the limit max_job_bytes = " +
                          GiB(static_cast<double>(limits.max_job_bytes)));
  }
  if (limits.max_job_work_seconds > 0 && cost.work_seconds > limits.max_job_work_seconds) {
    char text[160];
    std::snprintf(text, sizeof text,
                  ": the job needs an estimated %.0f s of work, over the limit "
                  "max_job_work_seconds = %.0f s",
                  cost.work_seconds, limits.max_job_work_seconds);
    throw EngineError(ErrorCode::kLimitExceeded, largest(&CostItem::seconds) + text);
  }
}

std::string JobCostText(const JobCost& cost) {
  nlohmann::json items = nlohmann::json::array();
  for (const CostItem& item : cost.items) {
    items.push_back({{"field", item.field}, {"bytes", item.bytes}, {"seconds", item.seconds}});
  }
  return nlohmann::json{{"face_size", cost.face_size},
                        {"peak_bytes", cost.peak_bytes},
                        {"work_seconds", cost.work_seconds},
                        {"items", items}}
      .dump();
}

}  // namespace probebake::engine
