#pragma once

// PAST's sizes and options (Zhu et al., ICRA 2024, Sec. IV). Plain types: no torch here.

#include <string>
#include <vector>

namespace assemble::learn {

/// What rides beside the assembly-probability head (the paper's Table I ablations).
enum class AuxHead {
  kPose,          ///< PAST: pose regression MLP_p(u_i) -> translation + axis-angle
  kNone,          ///< NoAux-PAST: the probability head alone
  kSegmentation,  ///< Seg-PAST: each target point is assigned to a remaining part or "assembled"
};
const char* ToString(AuxHead head);
/// "pose", "none" or "seg"; throws InputError otherwise.
AuxHead AuxHeadFromString(const std::string& name);

/// Every size of the network. Defaults are the small CPU configuration (SmallConfig()).
struct PastConfig {
  int hidden = 64;        ///< h: width of v, u and of every attention block
  int layers = 2;         ///< L: blocks of (self-attention, cross-attention)
  int heads = 4;          ///< attention heads (hidden must be divisible by it)
  int feedforward = 128;  ///< width of each block's feed-forward layer
  int knn = 20;           ///< k of the EdgeConv k-nearest-neighbour graphs
  std::vector<int> edge_channels = {32, 32, 64};  ///< DGCNN EdgeConv output widths
  int target_points = 256;  ///< N_t: points of the target blueprint cloud fed to the net
  int part_points = 128;    ///< N_r: points per remaining part
  AuxHead aux = AuxHead::kPose;
  double aux_weight = 0.1;  ///< weight of the auxiliary loss beside the probability MSE

  bool operator==(const PastConfig&) const = default;
};

/// The small configuration that trains on a 2-core CPU (the defaults above).
PastConfig SmallConfig();
/// The paper's sizes: h = 256, L = 8, 8 heads, N_t = 1024, N_r = 512, k = 20, DGCNN 64-64-128-256.
PastConfig PaperConfig();
/// "small" or "paper"; throws InputError otherwise.
PastConfig ConfigByName(const std::string& name);

/// Throws InputError (naming `source`) when a size is out of range.
void ValidateConfig(const PastConfig& config, const std::string& source);

/// JSON object with every field (the model file stores it); parsing checks every field and
/// throws InputError naming `source` on a missing or bad one.
std::string ConfigToJson(const PastConfig& config);
PastConfig ConfigFromJson(const std::string& json, const std::string& source);

}  // namespace assemble::learn
