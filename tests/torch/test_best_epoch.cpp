// Which epoch best.ckpt holds (ragrasp/train/best_epoch.h), and the epochs.csv column that breaks its ties.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "error_message.h"
#include "ragrasp/train/best_epoch.h"
#include "ragrasp/train/run_folder.h"
#include "test_support.h"

namespace ragrasp {
namespace {

EpochRow scored(int epoch, double mean, double sweeps) {
  EpochRow r;
  r.epoch = epoch;
  r.mean_acc = mean;
  r.sweeps_acc = sweeps;
  return r;
}

TEST(BestEpoch, AHigherValidationMeanTakesItWhateverTheSweeps) {
  EXPECT_EQ(weigh_against_best(scored(2, 0.90, 0.50), scored(1, 0.88, 0.80)), BestEpochChoice::kHigherMean);
  EXPECT_EQ(weigh_against_best(scored(2, 0.88, 0.80), scored(1, 0.90, 0.50)), BestEpochChoice::kStays);
  // Two microns of accuracy apart are not a tie: one image in 500,000.
  EXPECT_EQ(weigh_against_best(scored(2, 0.500002, 0.1), scored(1, 0.5, 0.2)), BestEpochChoice::kHigherMean);
  // A sweep mean that is not known plays no part when the means differ.
  EXPECT_EQ(weigh_against_best(scored(2, 0.9, NAN), scored(1, 0.8, 0.7)), BestEpochChoice::kHigherMean);
}

TEST(BestEpoch, TheSweepsBreakATieAndTheLaterEpochAFullOne) {
  // A main job's tie: 142 of 190 NSS and 60 of 60 SSS validation scenes right after both epochs; the second
  // epoch's grasps right more often at the stricter thresholds.
  const double mean = (142.0 / 190 + 1.0) / 2;
  EXPECT_EQ(weigh_against_best(scored(2, mean, 0.853), scored(1, mean, 0.841)), BestEpochChoice::kHigherSweeps);
  EXPECT_EQ(weigh_against_best(scored(2, mean, 0.841), scored(1, mean, 0.853)), BestEpochChoice::kStays);
  EXPECT_EQ(weigh_against_best(scored(2, mean, 0.853), scored(1, mean, 0.853)), BestEpochChoice::kLater);
}

TEST(BestEpoch, FiguresAsEpochsCsvRoundsThemAreEqual) {
  // A resumed run weighs the best epoch's figures as read back from epochs.csv, six decimals.
  const double mean = 166.0 / 190, sweeps = 0.8421052631;
  EXPECT_EQ(weigh_against_best(scored(3, mean, sweeps), scored(2, 0.873684, 0.842105)), BestEpochChoice::kLater);
  EXPECT_EQ(weigh_against_best(scored(3, 0.873684, 0.842105), scored(2, mean, sweeps)), BestEpochChoice::kLater);
}

TEST(BestEpoch, AnUnknownSweepMeanBreaksNoTie) {
  EXPECT_EQ(weigh_against_best(scored(2, 0.8, 0.7), scored(1, 0.8, NAN)), BestEpochChoice::kStays);
  EXPECT_EQ(weigh_against_best(scored(2, 0.8, NAN), scored(1, 0.8, 0.7)), BestEpochChoice::kStays);
}

TEST(EpochsCsv, RoundTripsTheSweepsColumnAndReadsThePreviousLayout) {
  const std::string dir = test::fresh_temp_dir("EpochsCsv", "layouts");
  EpochRow a = scored(1, 0.873684, 0.841053);
  a.loss = 3.34605, a.sss_acc = 1, a.nss_acc = 0.747368, a.images_per_s = 7.674, a.seconds = 628.73;
  EpochRow b = scored(2, 0.873684, NAN);  // a resumed older run's row, written again
  const std::string path = dir + "/epochs.csv";
  std::ofstream(path) << epochs_csv({a, b});
  const std::vector<EpochRow> rows = read_epochs_csv(path);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].epoch, 1);
  EXPECT_DOUBLE_EQ(rows[0].sweeps_acc, 0.841053);
  EXPECT_DOUBLE_EQ(rows[0].mean_acc, 0.873684);
  EXPECT_DOUBLE_EQ(rows[0].seconds, 628.73);
  EXPECT_TRUE(std::isnan(rows[1].sweeps_acc));

  const std::string old = dir + "/old.csv";
  std::ofstream(old) << "epoch,loss,loss_pos,loss_neg,loss_reg,sss_acc,nss_acc,mean_acc,images_per_s,seconds\n"
                     << "1,3.34605,0.575395,0.122547,0.969791,1.000000,0.747368,0.873684,7.674,628.73\n";
  const std::vector<EpochRow> old_rows = read_epochs_csv(old);
  ASSERT_EQ(old_rows.size(), 1u);
  EXPECT_DOUBLE_EQ(old_rows[0].mean_acc, 0.873684);
  EXPECT_DOUBLE_EQ(old_rows[0].seconds, 628.73);
  EXPECT_TRUE(std::isnan(old_rows[0].sweeps_acc));

  // A row of the previous layout under the new header is named, with its line.
  const std::string mixed = dir + "/mixed.csv";
  std::ofstream(mixed) << kEpochsCsvHeader << "\n"
                       << "1,3.34605,0.575395,0.122547,0.969791,1.000000,0.747368,0.873684,7.674,628.73\n";
  try {
    read_epochs_csv(mixed);
    FAIL() << "a ten-number row under the eleven-column header";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(mixed + ":2: not a row of the 11 numbers of epoch,"), std::string::npos)
        << e.what();
  }
}

// An epoch number must be a whole number from 1 that fits an int: "inf" and 1e10 parse as numbers too.
TEST(EpochsCsv, AnEpochNumberOutsideAnIntIsNamedWithItsLine) {
  const std::string dir = test::fresh_temp_dir("EpochsCsv", "epoch-numbers");
  for (const char* epoch : {"inf", "1e10", "0", "-3", "nan"}) {
    const std::string path = dir + "/epochs.csv";
    std::ofstream(path) << kEpochsCsvHeader << "\n"
                        << "1,3.3,0.5,0.1,0.9,1,0.7,0.8,7.6,628.7,0.8\n"
                        << epoch << ",1.4,0.2,0.04,0.4,1,0.7,0.8,7.6,628.7,0.8\n";
    const std::string error = test::runtime_error_of([&] { read_epochs_csv(path); }, "none");
    EXPECT_NE(error.find(path + ":3: not a row of the 11 numbers of epoch,"), std::string::npos)
        << epoch << ": " << error;
  }
}

}  // namespace
}  // namespace ragrasp
