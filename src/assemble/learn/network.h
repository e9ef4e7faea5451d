#pragma once

// Internal to the learn module (includes torch): the PAST network, batches and losses, shared by
// model.cc and trainer.cc. Never include this from a public header.

#include <torch/torch.h>

#include <string>
#include <vector>

#include "assemble/learn/config.h"
#include "assemble/learn/features.h"
#include "assemble/learn/model.h"

namespace assemble::learn::internal {

/// [B, N, C] points/features -> [B, N, k] indices of the k nearest (squared Euclidean; self
/// included): one batched matmul and a topk instead of a [B, N, N, C] difference tensor.
torch::Tensor Knn(const torch::Tensor& x, int k);

/// DGCNN EdgeConv (Wang et al. 2019): h(x_i, x_j) = LeakyReLU(BN(W [x_j - x_i, x_i])), max over
/// the k neighbours j. W [x_j - x_i, x_i] = W_a x_j + (W_b - W_a) x_i, so both products are taken
/// per point before the gather (k times fewer multiply-adds than a 1x1 conv over the edges).
struct EdgeConvImpl : torch::nn::Module {
  EdgeConvImpl(int in, int out);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& idx);
  torch::nn::Linear neighbor{nullptr}, center{nullptr};
  torch::nn::BatchNorm1d norm{nullptr};
};
TORCH_MODULE(EdgeConv);

/// Dynamic-graph DGCNN: [B, N, 6] -> per-point features [B, N, h]. The first graph is built on
/// positions, later ones in feature space; the layers' outputs are concatenated and fused.
struct DgcnnImpl : torch::nn::Module {
  DgcnnImpl(const std::vector<int>& channels, int hidden, int k);
  torch::Tensor forward(const torch::Tensor& cloud);
  std::vector<EdgeConv> convs;
  torch::nn::Linear fuse{nullptr};
  torch::nn::BatchNorm1d fuse_norm{nullptr};
  int k;
};
TORCH_MODULE(Dgcnn);

/// Pre-norm attention block: x = q + MHA(LN(q), LN(kv)); x = x + FF(LN(x)). Batch-first tensors
/// (libtorch 1.13's MultiheadAttention is sequence-first; the block transposes).
struct AttentionBlockImpl : torch::nn::Module {
  AttentionBlockImpl(int hidden, int heads, int feedforward, bool cross);
  /// `key_padding_mask` [B, Lk] bool, true = padding (ignored), or undefined.
  torch::Tensor forward(const torch::Tensor& q, const torch::Tensor& kv,
                        const torch::Tensor& key_padding_mask);
  torch::nn::LayerNorm norm_q{nullptr}, norm_kv{nullptr}, norm_ff{nullptr};
  torch::nn::MultiheadAttention attention{nullptr};
  torch::nn::Linear ff1{nullptr}, ff2{nullptr};
  bool cross;
};
TORCH_MODULE(AttentionBlock);

/// A padded batch. P = the most parts of any example in it.
struct Batch {
  torch::Tensor target;       ///< [B, N_t, 6]
  torch::Tensor parts;        ///< [R, N_r, 6]: the real parts of all examples, in order
  torch::Tensor part_index;   ///< [R] long: flat index b * P + slot of each real part
  torch::Tensor mask;         ///< [B, P] bool: true for real parts
  torch::Tensor labels;       ///< [B, P] float (0 where unknown)
  torch::Tensor prob_weight;  ///< [B, P] float: 1 where the label counts
  torch::Tensor poses;        ///< [B, P, 6]
  torch::Tensor pose_weight;  ///< [B, P] float: 1 where the pose counts
  torch::Tensor segment;      ///< [B, N_t] long: 0 = assembled, 1 + slot; undefined if unknown
  int64_t num_parts = 0;      ///< P
};
Batch MakeBatch(const std::vector<const PastExample*>& examples);

struct Output {
  torch::Tensor logits;   ///< [B, P] (probability = sigmoid)
  torch::Tensor pose;     ///< [B, P, 6] or undefined
  torch::Tensor segment;  ///< [B, N_t, P + 1] logits or undefined
};

struct PastNetImpl : torch::nn::Module {
  explicit PastNetImpl(const PastConfig& config);
  Output forward(const Batch& batch);
  /// The encoders: v [B, N_t, h] and the pooled part features [R, h].
  std::pair<torch::Tensor, torch::Tensor> Encode(const Batch& batch);
  /// Attention blocks and heads on v [B, N_t, h] and u [B, P, h] with padding [B, P] (true = pad).
  /// `first_self_attention_done`: v already went through FirstSelfAttention (which depends on
  /// the target alone, so a greedy sequence computes it once for all its steps).
  Output Attend(torch::Tensor v, torch::Tensor u, const torch::Tensor& padding,
                bool first_self_attention_done = false);
  /// The first block's v = Attn(v, v). Needs at least one layer.
  torch::Tensor FirstSelfAttention(const torch::Tensor& v);
  PastConfig config;
  Dgcnn target_encoder{nullptr}, part_encoder{nullptr};
  std::vector<AttentionBlock> self_v, self_u, cross_v, cross_u;
  torch::nn::LayerNorm final_u{nullptr}, final_v{nullptr};
  torch::nn::Sequential prob_head{nullptr}, pose_head{nullptr};
  torch::nn::Linear seg_query{nullptr}, seg_key{nullptr}, seg_assembled{nullptr};
};
TORCH_MODULE(PastNet);

struct Losses {
  torch::Tensor total, prob, aux;
  double expected_accuracy_sum = 0;  ///< sum over labelled examples of sum_i (p_i / sum p) y_i
  int labelled_examples = 0;
};
/// MSE of the probabilities against the labels, plus aux_weight x (pose: mean over parts of
/// |dt| + |dr|; seg: cross-entropy per target point).
Losses ComputeLosses(const PastConfig& config, const Output& out, const Batch& batch);

}  // namespace assemble::learn::internal

namespace assemble::learn {

struct PastModel::Impl {
  explicit Impl(const PastConfig& c) : config(c), net(c) {}
  PastConfig config;
  internal::PastNet net;
  std::string provenance;
};

enum class TorchUse { kInference, kTraining };
/// Sets libtorch's thread count once per process, on the first call: OMP_NUM_THREADS when set,
/// else every core for training and one thread for inference.
void ConfigureTorchThreads(TorchUse use = TorchUse::kInference);

}  // namespace assemble::learn
