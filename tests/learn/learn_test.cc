#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "assemble/common/error.h"
#include "assemble/common/rng.h"
#include "assemble/learn/eval.h"
#include "assemble/learn/features.h"
#include "assemble/learn/model.h"
#include "assemble/learn/past_sequencer.h"
#include "assemble/learn/train.h"
#include "tests/learn/learn_test_util.h"
#include "tests/test_util.h"

namespace assemble::learn {
namespace {

using dataset::BlueprintRecord;
using dataset::PartBits;
using dataset::PointCloud;
using dataset::Sample;

// A record with random clouds (no labels), for shape tests.
BlueprintRecord RandomRecord(std::uint32_t parts, std::uint64_t seed) {
  Rng rng(seed);
  const auto cloud = [&](int rows, double spread) {
    PointCloud c(rows, 6);
    for (int i = 0; i < rows; ++i) {
      Eigen::Vector3f n;
      for (int k = 0; k < 3; ++k) {
        c(i, k) = static_cast<float>(rng.Uniform(-spread, spread));
        n[k] = static_cast<float>(rng.Uniform(-1, 1));
      }
      c.row(i).tail<3>() = n.normalized().transpose();
    }
    return c;
  };
  BlueprintRecord r;
  r.id = "random";
  r.num_parts = parts;
  r.target = cloud(100, 10);
  for (std::uint32_t i = 0; i < parts; ++i) {
    r.part_clouds.push_back(cloud(40, 2));
    dataset::PoseVector pose;
    pose << static_cast<float>(i), 1, 2, 0.1f * i, 0.2f, -0.3f;
    r.poses.push_back(pose);
  }
  return r;
}

std::vector<std::uint32_t> Iota(std::uint32_t n) {
  std::vector<std::uint32_t> v(n);
  std::iota(v.begin(), v.end(), 0u);
  return v;
}

TEST(KnnTest, MatchesBruteForce) {
  Rng rng(3);
  Eigen::MatrixXf points(150, 3);
  for (Eigen::Index i = 0; i < points.size(); ++i) points.data()[i] = static_cast<float>(rng.Uniform());
  const int k = 7;
  const std::vector<std::int64_t> idx = KnnIndices(points, k);
  ASSERT_EQ(idx.size(), 150u * k);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    std::vector<std::pair<float, std::int64_t>> d;
    for (Eigen::Index j = 0; j < points.rows(); ++j) d.push_back({(points.row(i) - points.row(j)).squaredNorm(), j});
    std::sort(d.begin(), d.end());
    std::set<std::int64_t> expected, got;
    for (int m = 0; m < k; ++m) {
      expected.insert(d[m].second);
      got.insert(idx[i * k + m]);
    }
    EXPECT_EQ(got, expected) << "point " << i;
    EXPECT_TRUE(got.count(i)) << "self is its own nearest neighbour";
  }
}

TEST(FeaturesTest, NormalizedIntoTheUnitBallAndPosesPutPartsOnTheTarget) {
  const geometry::Assembly assembly = testing::Cups(1, true);
  dataset::CloudOptions clouds;
  clouds.target_points = 600;
  clouds.part_points = 200;
  const BlueprintRecord record = dataset::MakeBlueprintGeometry(assembly, clouds);
  PastConfig config = testing::TinyConfig();
  config.target_points = 600;
  config.part_points = 200;
  Rng rng(5);
  AugmentOptions augment;
  augment.jitter_sigma = 0;
  for (Rng* r : {static_cast<Rng*>(nullptr), &rng}) {
    const PastExample ex = MakeExample(record, {0, 1, 2}, {1, 0, 1}, {}, config, r, augment);
    EXPECT_LE(ex.target.leftCols<3>().rowwise().norm().maxCoeff(), 1.0f + 1e-4f);
    ASSERT_EQ(ex.parts.size(), 3u);
    ASSERT_EQ(ex.poses.size(), 3u);
    // Each part cloud, moved by its model-frame pose, lies on the (model-frame) target.
    for (std::size_t s = 0; s < 3; ++s) {
      const Eigen::Isometry3d X = dataset::FromPoseVector(ex.poses[s]);
      double worst = 0;
      for (Eigen::Index k = 0; k < ex.parts[s].rows(); k += 10) {
        const Eigen::Vector3d p = X * ex.parts[s].row(k).head<3>().transpose().cast<double>();
        const double d = (ex.target.leftCols<3>().cast<double>().rowwise() - p.transpose())
                             .rowwise()
                             .norm()
                             .minCoeff();
        worst = std::max(worst, d);
      }
      EXPECT_LT(worst, 0.15) << "part " << s;
      // And back in the blueprint frame the pose is the record's.
      const dataset::PoseVector back = ToBlueprintPose(ex, ex.poses[s]);
      EXPECT_LT((back.head<3>() - record.poses[s].head<3>()).norm(), 1e-3f);
      EXPECT_LT(RotationAngleBetween(back.tail<3>(), record.poses[s].tail<3>()), 1e-3);
    }
  }
}

class TinyModelTest : public ::testing::Test {
 protected:
  PastModel model_{testing::TinyConfig(), 7};
};

TEST_F(TinyModelTest, ShapesAndPaddingDoesNotChangeRealParts) {
  const BlueprintRecord small = RandomRecord(2, 1), big = RandomRecord(6, 2);
  const PastExample a = MakeExample(small, Iota(2), {}, {}, model_.config(), nullptr);
  const PastExample b = MakeExample(big, Iota(6), {}, {}, model_.config(), nullptr);
  const PastPrediction alone = model_.Predict({&a})[0];
  ASSERT_EQ(alone.probability.size(), 2u);
  ASSERT_EQ(alone.pose.size(), 2u);
  for (float p : alone.probability) EXPECT_TRUE(p >= 0 && p <= 1);
  const std::vector<PastPrediction> both = model_.Predict({&a, &b});  // a padded to 6 parts
  ASSERT_EQ(both[0].probability.size(), 2u);
  ASSERT_EQ(both[1].probability.size(), 6u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(both[0].probability[i], alone.probability[i], 1e-5);
    EXPECT_LT((both[0].pose[i] - alone.pose[i]).norm(), 1e-4);
  }
  const PastPrediction b_alone = model_.Predict({&b})[0];
  for (std::size_t i = 0; i < 6; ++i) EXPECT_NEAR(both[1].probability[i], b_alone.probability[i], 1e-5);
}

TEST_F(TinyModelTest, ProbabilitiesFollowTheOrderOfTheParts) {
  const BlueprintRecord r = RandomRecord(5, 4);
  const std::vector<std::uint32_t> order = {0, 1, 2, 3, 4}, shuffled = {3, 0, 4, 2, 1};
  const PastExample a = MakeExample(r, order, {}, {}, model_.config(), nullptr);
  const PastExample b = MakeExample(r, shuffled, {}, {}, model_.config(), nullptr);
  const PastPrediction pa = model_.Predict({&a})[0], pb = model_.Predict({&b})[0];
  for (std::size_t s = 0; s < shuffled.size(); ++s) {
    EXPECT_NEAR(pb.probability[s], pa.probability[shuffled[s]], 1e-5);
  }
  // The answer depends on which parts remain (not a constant).
  const PastExample c = MakeExample(r, {0, 1}, {}, {}, model_.config(), nullptr);
  const PastPrediction pc = model_.Predict({&c})[0];
  EXPECT_GT(std::abs(pc.probability[0] - pa.probability[0]) +
                std::abs(pc.probability[1] - pa.probability[1]),
            1e-6);
}

TEST_F(TinyModelTest, EncodedSubsetsGiveTheSameAnswerAsPredict) {
  const BlueprintRecord r = RandomRecord(5, 6);
  const PastModel::Encoded encoded =
      model_.Encode(MakeExample(r, Iota(5), {}, {}, model_.config(), nullptr));
  const std::vector<std::uint32_t> subset = {4, 1, 2};
  const PastExample ex = MakeExample(r, subset, {}, {}, model_.config(), nullptr);
  const PastPrediction direct = model_.Predict({&ex})[0];
  const PastPrediction cached = model_.PredictSubset(encoded, {4, 1, 2});
  ASSERT_EQ(cached.probability.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(cached.probability[i], direct.probability[i], 1e-5);
    EXPECT_LT((cached.pose[i] - direct.pose[i]).norm(), 1e-4);
  }
}

TEST_F(TinyModelTest, SaveLoadRoundTrip) {
  assemble::testing::TempDir dir;
  model_.set_provenance("{\"command\":\"test\"}");
  model_.Save(dir / "m.pt");
  const PastModel loaded = PastModel::Load(dir / "m.pt");
  EXPECT_EQ(loaded.config(), model_.config());
  EXPECT_EQ(loaded.provenance(), model_.provenance());
  EXPECT_EQ(loaded.num_parameters(), model_.num_parameters());
  const BlueprintRecord r = RandomRecord(3, 9);
  const PastExample ex = MakeExample(r, Iota(3), {}, {}, model_.config(), nullptr);
  const PastPrediction a = model_.Predict({&ex})[0], b = loaded.Predict({&ex})[0];
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(a.probability[i], b.probability[i]);
}

TEST(ModelFileTest, BadFilesAreInputErrors) {
  assemble::testing::TempDir dir;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(PastModel::Load(dir / "missing.pt"), InputError, "missing.pt");
  assemble::testing::WriteFile(dir / "junk.pt", "this is not a model");
  ASSEMBLE_EXPECT_THROWS_MESSAGE(PastModel::Load(dir / "junk.pt"), InputError, "junk.pt");
  // A real model file whose configuration does not fit its weights.
  PastConfig config = testing::TinyConfig();
  PastModel(config, 1).Save(dir / "ok.pt");
  EXPECT_NO_THROW(PastModel::Load(dir / "ok.pt"));
  PastConfig bad = config;
  bad.hidden = 0;
  EXPECT_THROW(PastModel(bad, 1), InputError);
}

TEST(ModelFileTest, CliExitsTwoOnABadModelFile) {
  assemble::testing::TempDir dir;
  assemble::testing::WriteFile(dir / "junk.pt", "not a model");
  const std::string binary = ASSEMBLE_BINARY;
  for (const std::string& command :
       {binary + " eval " + (dir / "junk.pt").string() + " " + dir.path().string(),
        binary + " plan " + (assemble::testing::SourceDir() / "examples/beam").string() +
            " --sequencer past --model " + (dir / "junk.pt").string() + " -o " +
            (dir / "out").string(),
        binary + " train " + dir.path().string() + " -o " + (dir / "run").string() +
            " --init " + (dir / "junk.pt").string()}) {
    const assemble::testing::CommandResult r = assemble::testing::RunCommand(command);
    EXPECT_EQ(r.exit_code, 2) << command << "\n" << r.err;
    EXPECT_NE(r.err.find("junk.pt: not a PAST model file"), std::string::npos) << r.err;
  }
  // --init takes the sizes from the model file: --config with it is refused.
  const assemble::testing::CommandResult r = assemble::testing::RunCommand(
      binary + " train " + dir.path().string() + " -o " + (dir / "run").string() + " --init " +
      (dir / "junk.pt").string() + " --config paper");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--init takes its sizes from the model file"), std::string::npos) << r.err;
}

TEST(SeqAccTest, FeasibilityFollowsTheStateGraph) {
  // Three parts: 0 must go first; then 1 or 2; 2 cannot follow {0} ∪ {1} (say it blocks).
  BlueprintRecord r;
  r.num_parts = 3;
  r.feasible_states = {0b000, 0b001, 0b011, 0b101};
  r.next_parts = {0b001, 0b110, 0b100, 0b010};
  EXPECT_TRUE(IsFeasibleSequence(r, {0, 1, 2}));
  EXPECT_TRUE(IsFeasibleSequence(r, {0, 2, 1}));
  EXPECT_FALSE(IsFeasibleSequence(r, {1, 0, 2}));  // 1 cannot go first
  EXPECT_FALSE(IsFeasibleSequence(r, {0, 1}));      // incomplete
  EXPECT_FALSE(IsFeasibleSequence(r, {0, 0, 1}));   // repeated
  r.next_parts[2] = 0;                              // nothing may follow {0, 1}
  EXPECT_FALSE(IsFeasibleSequence(r, {0, 1, 2}));
  EXPECT_TRUE(IsFeasibleSequence(r, {0, 2, 1}));
}

// Planner-labelled records from primitives: cup+peg+block (3 parts), two cups (4 parts).
class LearnDataTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    records_ = new std::vector<BlueprintRecord>();
    records_->push_back(testing::Record(testing::Cups(1, true), 256, 64));
    records_->push_back(testing::Record(testing::Cups(2, false), 256, 64));
    samples_ = new std::vector<Sample>();
    for (std::uint32_t b = 0; b < records_->size(); ++b) {
      for (Sample& s : dataset::MakeSamples((*records_)[b], b)) samples_->push_back(std::move(s));
    }
  }
  static void TearDownTestSuite() {
    delete records_;
    delete samples_;
  }
  static TrainOptions Options() {
    TrainOptions o;
    o.config = testing::TinyConfig();
    o.batch_size = 4;
    o.max_lr = 3e-3;
    o.show_progress = false;
    o.seed = 11;
    return o;
  }
  static std::vector<BlueprintRecord>* records_;
  static std::vector<Sample>* samples_;
};
std::vector<BlueprintRecord>* LearnDataTest::records_ = nullptr;
std::vector<Sample>* LearnDataTest::samples_ = nullptr;

TEST_F(LearnDataTest, RecordsHaveConstraints) {
  ASSERT_EQ(records_->size(), 2u);
  EXPECT_EQ((*records_)[0].num_sequences, 3);
  EXPECT_GE(samples_->size(), 10u);
}

TEST_F(LearnDataTest, TrainingLowersTheLossAndOverfitsATinySet) {
  assemble::testing::TempDir dir;
  TrainOptions o = Options();
  o.epochs = 20;
  o.max_lr = 5e-3;
  o.augment.rotate = false;
  o.augment.jitter_sigma = 0;
  TrainData data{records_, *samples_, {}};
  const TrainResult result = Train(data, o, dir.path());
  ASSERT_TRUE(result.completed);
  ASSERT_EQ(result.history.size(), 20u);
  EXPECT_LT(result.history.back().prob_loss, 0.5 * result.history.front().prob_loss);
  const PastModel model = PastModel::Load(result.model_path);
  const EvalResult eval = Evaluate(model, *records_, *samples_);
  EXPECT_GE(eval.expected_one_acc, 0.9) << FormatEvalTable("overfit", eval);
  EXPECT_EQ(eval.sequences, 2u);
  // Seq-Acc is what IsFeasibleSequence says of the greedy orders.
  double seq = 0;
  for (const BlueprintRecord& r : *records_) seq += IsFeasibleSequence(r, GreedySequence(model, r));
  EXPECT_DOUBLE_EQ(eval.seq_acc, seq / 2);
  for (const char* file : {"metrics.csv", "metrics.json", "report.html", "checkpoint.pt"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / file)) << file;
  }
  EXPECT_NE(assemble::testing::ReadFile(dir / "report.html").find("<svg"), std::string::npos);
}

TEST_F(LearnDataTest, ResumedTrainingContinuesIdentically) {
  assemble::testing::TempDir straight, split;
  TrainOptions o = Options();
  o.epochs = 3;
  TrainData data{records_, *samples_, {}};
  const TrainResult a = Train(data, o, straight.path());
  TrainOptions first = o;
  first.stop_after_epochs = 1;
  const TrainResult b1 = Train(data, first, split.path());
  EXPECT_FALSE(b1.completed);
  ASSERT_EQ(b1.history.size(), 1u);
  const TrainResult b2 = Train(data, o, split.path());
  EXPECT_TRUE(b2.resumed);
  ASSERT_TRUE(b2.completed);
  ASSERT_EQ(b2.history.size(), 3u);
  for (int e = 0; e < 3; ++e) EXPECT_EQ(a.history[e].loss, b2.history[e].loss) << "epoch " << e;
  const PastModel ma = PastModel::Load(a.model_path), mb = PastModel::Load(b2.model_path);
  const PastExample ex = MakeExample((*records_)[1], Iota(4), {}, {}, ma.config(), nullptr);
  const PastPrediction pa = ma.Predict({&ex})[0], pb = mb.Predict({&ex})[0];
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(pa.probability[i], pb.probability[i]);
  // Other options do not resume from that checkpoint.
  TrainOptions other = o;
  other.seed = 12;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(Train(data, other, split.path()), InputError, "checkpoint.pt");
}

TEST_F(LearnDataTest, InitStartsFromAModelsWeights) {
  assemble::testing::TempDir base, tuned, fresh;
  TrainOptions o = Options();
  o.epochs = 4;
  o.max_lr = 5e-3;
  TrainData data{records_, *samples_, *samples_};
  const TrainResult a = Train(data, o, base.path());
  ASSERT_TRUE(a.completed);
  // A second cycle from those weights at a learning rate too small to move them: the first epoch
  // starts where the base model ended, not where fresh weights start (only the batch norms'
  // running statistics move).
  TrainOptions warm = Options();
  warm.epochs = 1;
  warm.max_lr = 1e-9;
  warm.seed = 5;
  warm.init = a.model_path;
  const TrainResult b = Train(data, warm, tuned.path());
  ASSERT_TRUE(b.completed);
  TrainOptions cold = warm;
  cold.init.clear();
  const TrainResult c = Train(data, cold, fresh.path());
  const double warm_gap = std::abs(b.history[0].val_loss - a.history.back().val_loss);
  const double cold_gap = std::abs(c.history[0].val_loss - a.history.back().val_loss);
  EXPECT_LT(warm_gap, 2e-3);
  EXPECT_GT(cold_gap, 10 * warm_gap) << "fresh " << c.history[0].val_loss << ", from the model "
                                     << b.history[0].val_loss;
  const PastModel mb = PastModel::Load(b.model_path);
  EXPECT_NE(mb.provenance().find("\"init\""), std::string::npos) << mb.provenance();
  // The starting model is part of what a checkpoint must match.
  ASSEMBLE_EXPECT_THROWS_MESSAGE(Train(data, cold, tuned.path()), InputError, "checkpoint.pt");
  // Its sizes must be the training configuration's.
  TrainOptions other = warm;
  other.config.hidden = 24;
  assemble::testing::TempDir wrong;
  ASSEMBLE_EXPECT_THROWS_MESSAGE(Train(data, other, wrong.path()), InputError, "differ");
  other = warm;
  other.init = base.path() / "missing.pt";
  ASSEMBLE_EXPECT_THROWS_MESSAGE(Train(data, other, wrong.path()), InputError, "missing.pt");
}

TEST_F(LearnDataTest, AblationsTrain) {
  for (AuxHead aux : {AuxHead::kNone, AuxHead::kSegmentation}) {
    assemble::testing::TempDir dir;
    TrainOptions o = Options();
    o.config.aux = aux;
    o.epochs = 2;
    const TrainResult r = Train(TrainData{records_, *samples_, *samples_}, o, dir.path());
    ASSERT_TRUE(r.completed) << ToString(aux);
    EXPECT_TRUE(std::isfinite(r.history.back().loss));
    if (aux == AuxHead::kSegmentation) {
      EXPECT_GT(r.history.back().aux_loss, 0);
    } else {
      EXPECT_EQ(r.history.back().aux_loss, 0);
    }
    const PastModel m = PastModel::Load(r.model_path);
    EXPECT_EQ(m.config().aux, aux);
    EXPECT_EQ(Evaluate(m, *records_, *samples_).posed_parts, 0u);
  }
}

TEST_F(LearnDataTest, VerifiedSequencerGivesAFeasibleOrder) {
  auto model = std::make_shared<const PastModel>(testing::TinyConfig(), 3);  // untrained
  PastSequencerOptions options;
  options.contact_check = false;
  options.model_name = "untrained";
  PastSequencer sequencer(model, options);
  const geometry::Assembly assembly = testing::Cups(2, false);
  const plan::SequenceResult result = sequencer.Sequence(assembly);
  ASSERT_TRUE(result.solved) << result.message;
  ASSERT_EQ(result.order.size(), 4u);
  ASSERT_EQ(result.removal_paths.size(), 4u);
  EXPECT_TRUE(result.removal_paths[0].empty());
  for (std::size_t k = 1; k < 4; ++k) EXPECT_FALSE(result.removal_paths[k].empty());
  std::vector<std::uint32_t> order(result.order.begin(), result.order.end());
  EXPECT_TRUE(IsFeasibleSequence((*records_)[1], order)) << result.summary;
  EXPECT_GT(sequencer.stats().network_calls, 0u);
  EXPECT_NE(result.summary.find("untrained"), std::string::npos);
}

}  // namespace
}  // namespace assemble::learn
