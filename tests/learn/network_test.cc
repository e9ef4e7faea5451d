// The network's inference shortcuts against the plain formulas they replace (libtorch; the only
// test that includes the learn module's internal header).
#include <gtest/gtest.h>

#include "assemble/learn/network.h"

namespace assemble::learn::internal {
namespace {

// In eval mode EdgeConv folds its norm into the products and takes the max before the
// activation; it must equal max_j LeakyReLU(BN(W_a x_j + c_i)) with the running statistics,
// also when a norm scale is negative (the max then picks another neighbour).
TEST(EdgeConvTest, FoldedInferenceEqualsThePlainFormula) {
  torch::manual_seed(5);
  EdgeConv conv(6, 16);
  {
    torch::NoGradGuard no_grad;
    conv->norm->weight.copy_(torch::randn({16}));  // about half negative
    conv->norm->bias.copy_(torch::randn({16}));
    conv->norm->running_mean.copy_(torch::randn({16}));
    conv->norm->running_var.copy_(torch::rand({16}) + 0.1);
  }
  ASSERT_TRUE((conv->norm->weight < 0).any().item<bool>());
  conv->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::randn({2, 40, 6});
  const torch::Tensor idx = Knn(x.narrow(2, 0, 3), 7);
  const torch::Tensor fast = conv->forward(x, idx);
  // The plain formula, edge by edge.
  const int64_t b = 2, n = 40, k = 7;
  const torch::Tensor a = conv->neighbor(x), c = conv->center(x);
  torch::Tensor e = torch::empty({b, n, k, 16});
  for (int64_t i = 0; i < b; ++i) {
    e[i] = a[i].index_select(0, idx[i].reshape({-1})).view({n, k, 16}) + c[i].unsqueeze(1);
  }
  e = torch::batch_norm(e.reshape({-1, 16}), conv->norm->weight, conv->norm->bias,
                        conv->norm->running_mean, conv->norm->running_var, /*training=*/false,
                        0.1, conv->norm->options.eps(), /*cudnn_enabled=*/false)
          .view({b, n, k, 16});
  const torch::Tensor plain = torch::leaky_relu(e, 0.2).amax(2);
  ASSERT_EQ(fast.sizes(), plain.sizes());
  EXPECT_LT((fast - plain).abs().max().item<float>(), 1e-5f);
}

}  // namespace
}  // namespace assemble::learn::internal
