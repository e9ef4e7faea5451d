// The PAST network (libtorch), batching, losses, and the model file.
#include "assemble/learn/model.h"

#include <cmath>
#include <cstdlib>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "assemble/common/error.h"
#include "assemble/io/atomic_file.h"
#include "assemble/learn/network.h"

namespace assemble::learn {
namespace internal {

namespace nn = torch::nn;

torch::Tensor Knn(const torch::Tensor& x, int k) {
  torch::NoGradGuard no_grad;
  const int64_t n = x.size(1);
  const torch::Tensor inner = torch::bmm(x, x.transpose(1, 2));
  const torch::Tensor sq = (x * x).sum(-1, /*keepdim=*/true);
  const torch::Tensor neg_dist = 2 * inner - sq - sq.transpose(1, 2);
  return std::get<1>(neg_dist.topk(std::min<int64_t>(k, n), -1));
}

EdgeConvImpl::EdgeConvImpl(int in, int out) {
  neighbor = register_module("neighbor", nn::Linear(nn::LinearOptions(in, out).bias(false)));
  center = register_module("center", nn::Linear(nn::LinearOptions(in, out).bias(false)));
  norm = register_module("norm", nn::BatchNorm1d(out));
}

torch::Tensor EdgeConvImpl::forward(const torch::Tensor& x, const torch::Tensor& idx) {
  const int64_t b = x.size(0), n = x.size(1), k = idx.size(2);
  torch::Tensor a = neighbor(x);  // W_a x_j, per point
  torch::Tensor c = center(x);    // (W_b - W_a) x_i, per point
  const int64_t out = a.size(2);
  const torch::Tensor base = torch::arange(b, idx.options()).view({b, 1, 1}) * n;
  const torch::Tensor flat = (idx + base).reshape({-1});
  if (is_training()) {  // batch statistics over the edges: the norm needs every edge
    torch::Tensor e = a.reshape({b * n, out}).index_select(0, flat).view({b, n, k, out});
    e = e + c.unsqueeze(2);
    e = norm(e.reshape({-1, out})).view({b, n, k, out});
    return torch::leaky_relu(e, 0.2).amax(2);
  }
  // Inference: the norm is a fixed per-channel affine map s e + t, so it folds into both
  // products, and since LeakyReLU is increasing and s c_i + t is the same for every neighbour,
  // max_j LReLU(s (a_j + c_i) + t) = LReLU(max_j (s a_j) + s c_i + t): one gather and a max over
  // the [B, N, k, out] edges instead of five passes (the same values up to rounding).
  const torch::Tensor scale = norm->weight / torch::sqrt(norm->running_var + norm->options.eps());
  const torch::Tensor shift = norm->bias - norm->running_mean * scale;
  a = a * scale;
  c = torch::addcmul(shift, c, scale);
  const torch::Tensor m =
      a.reshape({b * n, out}).index_select(0, flat).view({b, n, k, out}).amax(2);
  return torch::leaky_relu(m + c, 0.2);
}

DgcnnImpl::DgcnnImpl(const std::vector<int>& channels, int hidden, int k_) : k(k_) {
  int in = 6, total = 0;
  for (std::size_t i = 0; i < channels.size(); ++i) {
    convs.push_back(register_module("conv" + std::to_string(i), EdgeConv(in, channels[i])));
    in = channels[i];
    total += channels[i];
  }
  fuse = register_module("fuse", nn::Linear(nn::LinearOptions(total, hidden).bias(false)));
  fuse_norm = register_module("fuse_norm", nn::BatchNorm1d(hidden));
}

torch::Tensor DgcnnImpl::forward(const torch::Tensor& cloud) {
  torch::Tensor x = cloud;
  std::vector<torch::Tensor> features;
  for (std::size_t i = 0; i < convs.size(); ++i) {
    const torch::Tensor idx = Knn(i == 0 ? cloud.narrow(2, 0, 3) : x, k);
    x = convs[i]->forward(x, idx);
    features.push_back(x);
  }
  const int64_t b = cloud.size(0), n = cloud.size(1);
  torch::Tensor y = fuse(torch::cat(features, -1));
  const int64_t h = y.size(2);
  return torch::leaky_relu(fuse_norm(y.reshape({-1, h})).view({b, n, h}), 0.2);
}

AttentionBlockImpl::AttentionBlockImpl(int hidden, int heads, int feedforward, bool cross_)
    : cross(cross_) {
  norm_q = register_module("norm_q", nn::LayerNorm(nn::LayerNormOptions({hidden})));
  if (cross) norm_kv = register_module("norm_kv", nn::LayerNorm(nn::LayerNormOptions({hidden})));
  norm_ff = register_module("norm_ff", nn::LayerNorm(nn::LayerNormOptions({hidden})));
  attention = register_module("attention",
                              nn::MultiheadAttention(nn::MultiheadAttentionOptions(hidden, heads)));
  ff1 = register_module("ff1", nn::Linear(hidden, feedforward));
  ff2 = register_module("ff2", nn::Linear(feedforward, hidden));
}

torch::Tensor AttentionBlockImpl::forward(const torch::Tensor& q, const torch::Tensor& kv,
                                          const torch::Tensor& key_padding_mask) {
  const torch::Tensor qn = norm_q(q);
  const torch::Tensor kvn = cross ? norm_kv(kv) : qn;
  const torch::Tensor kv_seq = kvn.transpose(0, 1);
  const torch::Tensor attended = std::get<0>(
      attention->forward(qn.transpose(0, 1), kv_seq, kv_seq, key_padding_mask, false));
  torch::Tensor x = q + attended.transpose(0, 1);
  return x + ff2(torch::gelu(ff1(norm_ff(x))));
}

PastNetImpl::PastNetImpl(const PastConfig& c) : config(c) {
  const int h = c.hidden;
  target_encoder = register_module("target_encoder", Dgcnn(c.edge_channels, h, c.knn));
  part_encoder = register_module("part_encoder", Dgcnn(c.edge_channels, h, c.knn));
  for (int l = 0; l < c.layers; ++l) {
    const std::string s = std::to_string(l);
    self_v.push_back(register_module("self_v" + s, AttentionBlock(h, c.heads, c.feedforward, false)));
    self_u.push_back(register_module("self_u" + s, AttentionBlock(h, c.heads, c.feedforward, false)));
    cross_v.push_back(register_module("cross_v" + s, AttentionBlock(h, c.heads, c.feedforward, true)));
    cross_u.push_back(register_module("cross_u" + s, AttentionBlock(h, c.heads, c.feedforward, true)));
  }
  final_u = register_module("final_u", nn::LayerNorm(nn::LayerNormOptions({h})));
  prob_head = register_module(
      "prob_head", nn::Sequential(nn::Linear(h, h), nn::ReLU(), nn::Linear(h, 1)));
  if (c.aux == AuxHead::kPose) {
    pose_head = register_module(
        "pose_head", nn::Sequential(nn::Linear(h, h), nn::ReLU(), nn::Linear(h, 6)));
  } else if (c.aux == AuxHead::kSegmentation) {
    final_v = register_module("final_v", nn::LayerNorm(nn::LayerNormOptions({h})));
    seg_query = register_module("seg_query", nn::Linear(h, h));
    seg_key = register_module("seg_key", nn::Linear(h, h));
    seg_assembled = register_module("seg_assembled", nn::Linear(h, 1));
  }
}

std::pair<torch::Tensor, torch::Tensor> PastNetImpl::Encode(const Batch& batch) {
  return {target_encoder(batch.target), part_encoder(batch.parts).amax(1)};
}

Output PastNetImpl::forward(const Batch& batch) {
  const int64_t b = batch.target.size(0), p = batch.num_parts, h = config.hidden;
  auto [v, pooled] = Encode(batch);  // [B, N_t, h], [R, h]
  torch::Tensor u = torch::index_copy(torch::zeros({b * p, h}, pooled.options()), 0,
                                      batch.part_index, pooled)
                        .view({b, p, h});
  return Attend(std::move(v), std::move(u), batch.mask.logical_not());
}

torch::Tensor PastNetImpl::FirstSelfAttention(const torch::Tensor& v) {
  return self_v[0](v, v, torch::Tensor());
}

Output PastNetImpl::Attend(torch::Tensor v, torch::Tensor u, const torch::Tensor& padding,
                           bool first_self_attention_done) {
  const int64_t h = config.hidden;
  for (int l = 0; l < config.layers; ++l) {
    if (l > 0 || !first_self_attention_done) v = self_v[l](v, v, torch::Tensor());
    u = self_u[l](u, u, padding);
    // The last block's v̂ = Attn(U, v) feeds only the segmentation head: without it, not computed
    // (nothing downstream reads it, so the outputs and the gradients are the same).
    const bool last = l + 1 == config.layers;
    torch::Tensor v_next = last && config.aux != AuxHead::kSegmentation
                               ? v
                               : cross_v[l](v, u, padding);
    torch::Tensor u_next = cross_u[l](u, v, torch::Tensor());
    v = std::move(v_next);
    u = std::move(u_next);
  }
  const torch::Tensor un = final_u(u);
  Output out;
  out.logits = prob_head->forward(un).squeeze(-1);
  if (config.aux == AuxHead::kPose) {
    out.pose = pose_head->forward(un);
  } else if (config.aux == AuxHead::kSegmentation) {
    const torch::Tensor vn = final_v(v);
    torch::Tensor scores =
        torch::bmm(seg_query(vn), seg_key(un).transpose(1, 2)) / std::sqrt(static_cast<double>(h));
    scores = scores.masked_fill(padding.unsqueeze(1), -1e4);
    out.segment = torch::cat({seg_assembled(vn), scores}, -1);
  }
  return out;
}

Batch MakeBatch(const std::vector<const PastExample*>& examples) {
  ASSEMBLE_THROW_UNLESS(!examples.empty(), "MakeBatch: no examples");
  const int64_t b = static_cast<int64_t>(examples.size());
  const int64_t nt = examples[0]->target.rows();
  int64_t p = 0, r = 0, nr = -1;
  bool segments = true;
  for (const PastExample* ex : examples) {
    ASSEMBLE_THROW_UNLESS(ex->target.rows() == nt, "MakeBatch: target clouds differ in size");
    ASSEMBLE_THROW_UNLESS(!ex->parts.empty(), "MakeBatch: an example has no parts");
    p = std::max<int64_t>(p, static_cast<int64_t>(ex->parts.size()));
    r += static_cast<int64_t>(ex->parts.size());
    for (const dataset::PointCloud& cloud : ex->parts) {
      if (nr < 0) nr = cloud.rows();
      ASSEMBLE_THROW_UNLESS(cloud.rows() == nr, "MakeBatch: part clouds differ in size");
    }
    segments = segments && ex->segment.size() == static_cast<std::size_t>(nt);
  }
  Batch batch;
  batch.num_parts = p;
  batch.target = torch::empty({b, nt, 6});
  batch.parts = torch::empty({r, nr, 6});
  batch.part_index = torch::empty({r}, torch::kLong);
  batch.mask = torch::zeros({b, p}, torch::kBool);
  batch.labels = torch::zeros({b, p});
  batch.prob_weight = torch::zeros({b, p});
  batch.poses = torch::zeros({b, p, 6});
  batch.pose_weight = torch::zeros({b, p});
  if (segments) batch.segment = torch::empty({b, nt}, torch::kLong);
  float* target = batch.target.data_ptr<float>();
  float* parts = batch.parts.data_ptr<float>();
  int64_t* part_index = batch.part_index.data_ptr<int64_t>();
  bool* mask = batch.mask.data_ptr<bool>();
  float* labels = batch.labels.data_ptr<float>();
  float* prob_weight = batch.prob_weight.data_ptr<float>();
  float* poses = batch.poses.data_ptr<float>();
  float* pose_weight = batch.pose_weight.data_ptr<float>();
  int64_t row = 0;
  for (int64_t i = 0; i < b; ++i) {
    const PastExample& ex = *examples[i];
    std::copy_n(ex.target.data(), nt * 6, target + i * nt * 6);
    const bool labelled = !ex.labels.empty() && !ex.pose_only;
    const bool posed = ex.poses.size() == ex.parts.size();
    for (std::size_t s = 0; s < ex.parts.size(); ++s, ++row) {
      const int64_t flat = i * p + static_cast<int64_t>(s);
      std::copy_n(ex.parts[s].data(), nr * 6, parts + row * nr * 6);
      part_index[row] = flat;
      mask[flat] = true;
      if (labelled) {
        labels[flat] = ex.labels[s];
        prob_weight[flat] = 1;
      }
      if (posed) {
        for (int c = 0; c < 6; ++c) poses[flat * 6 + c] = ex.poses[s][c];
        pose_weight[flat] = 1;
      }
    }
    if (segments) {
      int64_t* seg = batch.segment.data_ptr<int64_t>() + i * nt;
      for (int64_t j = 0; j < nt; ++j) seg[j] = ex.segment[j] + 1;
    }
  }
  return batch;
}

Losses ComputeLosses(const PastConfig& config, const Output& out, const Batch& batch) {
  Losses losses;
  const torch::Tensor prob = torch::sigmoid(out.logits);
  losses.prob = ((prob - batch.labels).pow(2) * batch.prob_weight).sum() /
                batch.prob_weight.sum().clamp_min(1);
  losses.total = losses.prob;
  if (config.aux == AuxHead::kPose && out.pose.defined()) {
    const torch::Tensor d = out.pose - batch.poses;
    const torch::Tensor dt = (d.narrow(2, 0, 3).pow(2).sum(-1) + 1e-8).sqrt();
    const torch::Tensor dr = (d.narrow(2, 3, 3).pow(2).sum(-1) + 1e-8).sqrt();
    losses.aux = ((dt + dr) * batch.pose_weight).sum() / batch.pose_weight.sum().clamp_min(1);
  } else if (config.aux == AuxHead::kSegmentation && out.segment.defined() &&
             batch.segment.defined()) {
    losses.aux = torch::nn::functional::cross_entropy(
        out.segment.reshape({-1, out.segment.size(2)}), batch.segment.reshape({-1}));
  }
  if (losses.aux.defined()) losses.total = losses.total + config.aux_weight * losses.aux;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor m = batch.mask.to(torch::kFloat);
    const torch::Tensor pm = prob.detach() * m + 1e-12 * m;
    const torch::Tensor acc = (pm * batch.labels).sum(1) / pm.sum(1);
    const torch::Tensor labelled = batch.prob_weight.sum(1) > 0;
    losses.labelled_examples = static_cast<int>(labelled.sum().item<int64_t>());
    losses.expected_accuracy_sum = (acc * labelled.to(torch::kFloat)).sum().item<double>();
  }
  return losses;
}

}  // namespace internal

void ConfigureTorchThreads(TorchUse use) {
  static std::once_flag once;
  std::call_once(once, [use] {
    // Inference runs one example at a time through ops of a few thousand values, where threads
    // only add synchronisation: on this project's 2-vCPU machine two threads made the greedy
    // sequence 2.5x slower (CT 65.6 against 26.1 ms on the real assemblies).
    int threads = use == TorchUse::kTraining
                      ? static_cast<int>(std::thread::hardware_concurrency())
                      : 1;
    if (const char* env = std::getenv("OMP_NUM_THREADS")) threads = std::atoi(env);
    torch::set_num_threads(std::max(1, threads));
  });
}

PastModel::PastModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

PastModel::PastModel(const PastConfig& config, std::uint64_t seed) {
  ValidateConfig(config, "model configuration");
  ConfigureTorchThreads();
  torch::manual_seed(seed);
  impl_ = std::make_unique<Impl>(config);
}

PastModel::~PastModel() = default;
PastModel::PastModel(PastModel&&) noexcept = default;
PastModel& PastModel::operator=(PastModel&&) noexcept = default;

const PastConfig& PastModel::config() const { return impl_->config; }
const std::string& PastModel::provenance() const { return impl_->provenance; }
void PastModel::set_provenance(std::string provenance) { impl_->provenance = std::move(provenance); }

std::size_t PastModel::num_parameters() const {
  std::size_t n = 0;
  for (const torch::Tensor& p : impl_->net->parameters()) n += static_cast<std::size_t>(p.numel());
  return n;
}

void PastModel::Save(const std::filesystem::path& path) const {
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(std::string(kModelFormat)));
  archive.write("config", c10::IValue(ConfigToJson(impl_->config)));
  archive.write("provenance", c10::IValue(impl_->provenance));
  torch::serialize::OutputArchive weights;
  impl_->net->save(weights);
  archive.write("weights", weights);
  std::ostringstream stream;
  archive.save_to(stream);
  io::WriteFileAtomically(path, stream.str());
}

PastModel PastModel::Load(const std::filesystem::path& path) {
  const std::string name = path.string();
  ASSEMBLE_INPUT_UNLESS(std::filesystem::is_regular_file(path), "{}: no such model file", name);
  ConfigureTorchThreads();
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(name);
  } catch (const std::exception&) {
    throw InputError(fmt::format("{}: not a PAST model file (not a torch archive)", name));
  }
  c10::IValue format, config_json, provenance;
  ASSEMBLE_INPUT_UNLESS(archive.try_read("format", format) && format.isString() &&
                            format.toStringRef() == kModelFormat,
                        "{}: not a {} model file", name, kModelFormat);
  ASSEMBLE_INPUT_UNLESS(archive.try_read("config", config_json) && config_json.isString(),
                        "{}: model file has no configuration", name);
  auto impl = std::make_unique<Impl>(ConfigFromJson(config_json.toStringRef(), name));
  if (archive.try_read("provenance", provenance) && provenance.isString()) {
    impl->provenance = provenance.toStringRef();
  }
  std::map<std::string, std::vector<int64_t>> expected;
  for (const auto& item : impl->net->named_parameters()) expected[item.key()] = item.value().sizes().vec();
  for (const auto& item : impl->net->named_buffers()) expected[item.key()] = item.value().sizes().vec();
  torch::serialize::InputArchive weights;
  ASSEMBLE_INPUT_UNLESS(archive.try_read("weights", weights), "{}: model file has no weights",
                        name);
  try {
    impl->net->load(weights);
  } catch (const std::exception& e) {
    std::string what = e.what();
    what = what.substr(0, what.find('\n'));
    throw InputError(fmt::format("{}: weights do not fit the configuration ({})", name, what));
  }
  const auto check = [&](const std::string& key, const torch::Tensor& t) {
    ASSEMBLE_INPUT_UNLESS(expected.count(key) && expected[key] == t.sizes().vec(),
                          "{}: tensor {} has the wrong shape for the configuration", name, key);
    if (t.is_floating_point()) {
      ASSEMBLE_INPUT_UNLESS(torch::isfinite(t).all().item<bool>(),
                            "{}: tensor {} holds NaN or infinite values", name, key);
    }
  };
  for (const auto& item : impl->net->named_parameters()) check(item.key(), item.value());
  for (const auto& item : impl->net->named_buffers()) check(item.key(), item.value());
  return PastModel(std::move(impl));
}

std::vector<PastPrediction> PastModel::Predict(const std::vector<const PastExample*>& batch) const {
  if (batch.empty()) return {};
  torch::NoGradGuard no_grad;
  internal::PastNet& net = const_cast<internal::PastNet&>(impl_->net);
  net->eval();
  const internal::Batch b = internal::MakeBatch(batch);
  const internal::Output out = net->forward(b);
  const torch::Tensor prob = torch::sigmoid(out.logits).contiguous();
  const torch::Tensor pose = out.pose.defined() ? out.pose.contiguous() : torch::Tensor();
  std::vector<PastPrediction> predictions(batch.size());
  const float* pp = prob.data_ptr<float>();
  for (std::size_t i = 0; i < batch.size(); ++i) {
    const std::size_t n = batch[i]->parts.size();
    for (std::size_t s = 0; s < n; ++s) {
      const int64_t flat = static_cast<int64_t>(i) * b.num_parts + static_cast<int64_t>(s);
      predictions[i].probability.push_back(pp[flat]);
      if (pose.defined()) {
        dataset::PoseVector v;
        for (int c = 0; c < 6; ++c) v[c] = pose.data_ptr<float>()[flat * 6 + c];
        predictions[i].pose.push_back(v);
      }
    }
  }
  return predictions;
}

struct PastModel::Encoded::Data {
  torch::Tensor v;       // [1, N_t, h]: the target's features after the first self-attention,
                         // which does not depend on the remaining parts
  torch::Tensor pooled;  // [P, h]
};
PastModel::Encoded::Encoded() = default;
PastModel::Encoded::~Encoded() = default;
PastModel::Encoded::Encoded(Encoded&&) noexcept = default;
PastModel::Encoded& PastModel::Encoded::operator=(Encoded&&) noexcept = default;

PastModel::Encoded PastModel::Encode(const PastExample& example) const {
  torch::NoGradGuard no_grad;
  internal::PastNet& net = const_cast<internal::PastNet&>(impl_->net);
  net->eval();
  auto [v, pooled] = net->Encode(internal::MakeBatch({&example}));
  Encoded encoded;
  encoded.data = std::make_unique<Encoded::Data>();
  encoded.data->v = net->config.layers > 0 ? net->FirstSelfAttention(v) : std::move(v);
  encoded.data->pooled = std::move(pooled);
  return encoded;
}

PastPrediction PastModel::PredictSubset(const Encoded& encoded,
                                        const std::vector<std::size_t>& slots) const {
  ASSEMBLE_THROW_UNLESS(encoded.data != nullptr && !slots.empty(), "PredictSubset: nothing to do");
  torch::NoGradGuard no_grad;
  internal::PastNet& net = const_cast<internal::PastNet&>(impl_->net);
  net->eval();
  std::vector<int64_t> index;
  for (std::size_t s : slots) {
    ASSEMBLE_THROW_UNLESS(static_cast<int64_t>(s) < encoded.data->pooled.size(0),
                          "PredictSubset: slot {} out of range", s);
    index.push_back(static_cast<int64_t>(s));
  }
  const torch::Tensor u =
      encoded.data->pooled.index_select(0, torch::tensor(index, torch::kLong)).unsqueeze(0);
  const internal::Output out =
      net->Attend(encoded.data->v, u,
                  torch::zeros({1, static_cast<int64_t>(slots.size())}, torch::kBool),
                  /*first_self_attention_done=*/true);
  const torch::Tensor prob = torch::sigmoid(out.logits).contiguous();
  PastPrediction p;
  p.probability.assign(prob.data_ptr<float>(), prob.data_ptr<float>() + prob.numel());
  if (out.pose.defined()) {
    const torch::Tensor pose = out.pose.contiguous();
    for (std::size_t s = 0; s < slots.size(); ++s) {
      dataset::PoseVector v;
      for (int c = 0; c < 6; ++c) v[c] = pose.data_ptr<float>()[s * 6 + c];
      p.pose.push_back(v);
    }
  }
  return p;
}

std::vector<std::int64_t> KnnIndices(const Eigen::MatrixXf& points, int k) {
  ConfigureTorchThreads();
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = points;
  const torch::Tensor x =
      torch::from_blob(const_cast<float*>(rm.data()), {1, rm.rows(), rm.cols()}).clone();
  const torch::Tensor idx = internal::Knn(x, k).contiguous();
  return std::vector<std::int64_t>(idx.data_ptr<int64_t>(), idx.data_ptr<int64_t>() + idx.numel());
}

}  // namespace assemble::learn
