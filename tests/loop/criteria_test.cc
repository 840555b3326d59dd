// Pass criteria on report.json paths: parsing, every operator, list elements by name, and a metric that is missing or
// not a number failing rather than passing.

#include "sim/loop/criteria.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"

namespace tb::loop {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr const char* kReport = R"({
  "scores": {"aggregate_command_vs_follower": {"error": {"rmse": 0.002}, "lag": {"lag_s": null}},
             "joints": [{"name": "shoulder_pan", "error": 0.5}, {"name": "wrist_flex", "error": 0.25}]},
  "stats": {"clamped_targets": 0, "label": "x"}
})";

CriterionResult Evaluate(const std::string& text) {
  const Criterion criterion = ParseCriterion(text);
  return EvaluateCriteria({&criterion, 1}, kReport).front();
}

TEST(CriteriaTest, ParsesPathOperatorAndNumber) {
  const Criterion c = ParseCriterion("  scores.ee.position_mm.p95_abs<=10.5 ");
  EXPECT_EQ(c.metric, "scores.ee.position_mm.p95_abs");
  EXPECT_EQ(c.op, "<=");
  EXPECT_EQ(c.threshold, 10.5);
  EXPECT_EQ(c.text, "scores.ee.position_mm.p95_abs<=10.5");
  EXPECT_EQ(ParseCriterion("a != -1e-3").op, "!=");
  EXPECT_EQ(ParseCriterion("a != -1e-3").threshold, -1e-3);
}

TEST(CriteriaTest, RefusesWhatIsNotMetricOperatorNumber) {
  EXPECT_THAT([] { (void)ParseCriterion("scores.rmse small"); },
              ThrowsMessage<tb::Error>(HasSubstr("criterion 'scores.rmse small': no comparison")));
  EXPECT_THAT([] { (void)ParseCriterion("scores.rmse < fast"); },
              ThrowsMessage<tb::Error>(HasSubstr("'fast' is not a finite number")));
  EXPECT_THAT([] { (void)ParseCriterion("< 2"); }, ThrowsMessage<tb::Error>(HasSubstr("expected METRIC OP NUMBER")));
  EXPECT_THAT([] { (void)ParseCriterion("a =< 2"); }, ThrowsMessage<tb::Error>(HasSubstr("expected METRIC OP NUMBER")));
  EXPECT_THAT([] { (void)ParseCriterion("a < nan"); }, ThrowsMessage<tb::Error>(HasSubstr("not a finite number")));
}

TEST(CriteriaTest, EveryOperatorCompares) {
  EXPECT_TRUE(Evaluate("stats.clamped_targets == 0").passed);
  EXPECT_FALSE(Evaluate("stats.clamped_targets != 0").passed);
  EXPECT_TRUE(Evaluate("scores.aggregate_command_vs_follower.error.rmse < 0.01").passed);
  EXPECT_FALSE(Evaluate("scores.aggregate_command_vs_follower.error.rmse > 0.01").passed);
  EXPECT_TRUE(Evaluate("scores.aggregate_command_vs_follower.error.rmse >= 0.002").passed);
  EXPECT_TRUE(Evaluate("scores.aggregate_command_vs_follower.error.rmse <= 0.002").passed);
  const CriterionResult result = Evaluate("scores.aggregate_command_vs_follower.error.rmse < 0.001");
  EXPECT_FALSE(result.passed);
  EXPECT_EQ(result.measured, 0.002);
  EXPECT_EQ(result.verdict, "scores.aggregate_command_vs_follower.error.rmse = 0.002 (< 0.001 required)");
}

TEST(CriteriaTest, AListElementIsSelectedByItsName) {
  EXPECT_EQ(Evaluate("scores.joints.wrist_flex.error < 1").measured, 0.25);
  EXPECT_EQ(Evaluate("scores.joints.shoulder_pan.error < 1").measured, 0.5);
}

TEST(CriteriaTest, AMissingOrNonNumericMetricFails) {
  const CriterionResult missing = Evaluate("scores.joints.elbow.error < 1");
  EXPECT_FALSE(missing.passed);
  EXPECT_EQ(missing.verdict, "scores.joints.elbow.error: the report has no 'elbow' in 'scores.joints'");
  const CriterionResult null = Evaluate("scores.aggregate_command_vs_follower.lag.lag_s < 1");
  EXPECT_FALSE(null.passed);
  EXPECT_THAT(null.verdict, HasSubstr("is null (not measured), not a number"));
  EXPECT_FALSE(Evaluate("stats.label == 0").passed);
  EXPECT_FALSE(Evaluate("nothing < 1").passed);
  EXPECT_THAT([] { (void)EvaluateCriteria({}, "{not json"); }, ThrowsMessage<tb::Error>(HasSubstr("not JSON")));
}

// What tune optimises: the number a criterion on the same path would measure, read without a criterion.
TEST(CriteriaTest, ReadMetricReadsWhatACriterionMeasures) {
  EXPECT_EQ(ReadMetric(kReport, "scores.aggregate_command_vs_follower.error.rmse"), 0.002);
  EXPECT_EQ(ReadMetric(kReport, "scores.joints.wrist_flex.error"), 0.25);
  EXPECT_EQ(ReadMetric(kReport, "scores.aggregate_command_vs_follower.lag.lag_s"), std::nullopt);  // null
  EXPECT_EQ(ReadMetric(kReport, "stats.label"), std::nullopt);                                     // not a number
  EXPECT_EQ(ReadMetric(kReport, "scores.joints.elbow.error"), std::nullopt);                       // missing
  EXPECT_THAT([] { (void)ReadMetric("{not json", "a"); }, ThrowsMessage<tb::Error>(HasSubstr("not JSON")));
  CheckMetricPath("scores.joints.wrist_flex.error", "--objective");
  EXPECT_THAT([] { CheckMetricPath("a b", "--objective"); },
              ThrowsMessage<tb::Error>(HasSubstr("--objective 'a b': expected a report.json path")));
  EXPECT_THAT([] { CheckMetricPath("", "--objective"); }, ThrowsMessage<tb::Error>(HasSubstr("--objective ''")));
}

}  // namespace
}  // namespace tb::loop
