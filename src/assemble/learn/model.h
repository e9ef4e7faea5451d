#pragma once

// PAST, the Part Assembly Sequence Transformer (Zhu et al., ICRA 2024, Sec. IV-A): from the target
// blueprint cloud and the remaining parts' clouds, the probability that each remaining part can
// be assembled next. libtorch lives behind the pimpl; this header is torch-free.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "assemble/dataset/sample.h"
#include "assemble/learn/config.h"
#include "assemble/learn/features.h"

namespace assemble::learn {

/// The format tag stored in every model file.
inline constexpr const char* kModelFormat = "assemble-past/1";

/// One example's answer, per remaining part in the example's order.
struct PastPrediction {
  std::vector<float> probability;          ///< P(M_i) in [0, 1]
  std::vector<dataset::PoseVector> pose;   ///< model frame; empty without the pose head
};

/// The network and its weights. Inference is const and runs without gradients; training goes
/// through Train (train.h). Sets libtorch to use every core (or OMP_NUM_THREADS) once.
class PastModel {
 public:
  /// Fresh weights, initialized from `seed`. Throws InputError on a bad configuration.
  explicit PastModel(const PastConfig& config, std::uint64_t seed = 1);
  ~PastModel();
  PastModel(PastModel&&) noexcept;
  PastModel& operator=(PastModel&&) noexcept;

  /// Reads a model file (format kModelFormat, see docs/formats.md). Throws InputError naming the
  /// file when it is missing, not a model file, or holds weights that do not fit its configuration.
  static PastModel Load(const std::filesystem::path& path);
  /// Writes the configuration, the weights and the provenance atomically.
  void Save(const std::filesystem::path& path) const;

  const PastConfig& config() const;
  std::size_t num_parameters() const;
  /// Free-form text saved with the weights (how the model was trained).
  const std::string& provenance() const;
  void set_provenance(std::string provenance);

  /// Inference in evaluation mode: one prediction per example. Examples may have different
  /// numbers of parts (padded and masked inside); each must have at least one part.
  std::vector<PastPrediction> Predict(const std::vector<const PastExample*>& batch) const;

  /// The encoders' output for one example (the target's per-point features and every part's
  /// pooled feature), so that predictions for subsets of its parts skip the DGCNNs: a greedy
  /// sequence encodes once and runs only the attention blocks and heads per step. Same answers
  /// as Predict on the subset.
  class Encoded {
   public:
    Encoded();
    ~Encoded();
    Encoded(Encoded&&) noexcept;
    Encoded& operator=(Encoded&&) noexcept;
    struct Data;
    std::unique_ptr<Data> data;
  };
  Encoded Encode(const PastExample& example) const;
  /// Prediction for the parts `slots` (indices into the encoded example's parts, in this order).
  PastPrediction PredictSubset(const Encoded& encoded, const std::vector<std::size_t>& slots) const;

  struct Impl;
  Impl& impl() { return *impl_; }
  const Impl& impl() const { return *impl_; }

 private:
  explicit PastModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The k nearest neighbours (self included) of every point of a cloud, as computed inside the
/// network (matmul + topk): row-major [num_points x k] indices. For tests and benchmarks.
std::vector<std::int64_t> KnnIndices(const Eigen::MatrixXf& points, int k);

}  // namespace assemble::learn
