#include "curb/dds/admission.hpp"

#include <gtest/gtest.h>

#include <chrono>

namespace curb::dds {
namespace {

using Clock = std::chrono::system_clock;

Clock::time_point In(Clock::time_point t, double seconds) {
  return t + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

// Two workers, a queue of 4, a service that takes 10 ms, shedding beyond one compute time of wait.
AdmissionState TwoWorkers(std::size_t waiting, std::size_t busy) {
  AdmissionState s;
  s.load.waiting = waiting;
  s.load.busy = busy;
  s.capacity = 4;
  s.workers = 2;
  s.compute_s = 0.010;
  s.shed_wait_factor = 1.0;
  return s;
}

TEST(Admission, AdmitsWhileAWorkerIsFreeOrTheWaitIsShort) {
  const auto now = Clock::now();
  EXPECT_TRUE(Admit(TwoWorkers(0, 0), now, In(now, 0.2)).ok());
  EXPECT_TRUE(Admit(TwoWorkers(0, 1), now, In(now, 0.2)).ok()) << "one worker free";
  // Both busy, none waiting: one request ahead beyond the workers, 5 ms expected (<= 10 ms).
  EXPECT_TRUE(Admit(TwoWorkers(0, 2), now, In(now, 0.2)).ok());
  // One waiting: 2 ahead, 10 ms expected, equal to the limit.
  EXPECT_TRUE(Admit(TwoWorkers(1, 2), now, In(now, 0.2)).ok());
}

TEST(Admission, ShedsWhenTheExpectedWaitExceedsTheFactorNamingBoth) {
  const auto now = Clock::now();
  const Status s = Admit(TwoWorkers(2, 2), now, In(now, 0.2));  // 3 ahead: 15 ms > 10 ms
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(s.message().find("expected wait 15.0"), std::string::npos) << s.ToString();
  EXPECT_NE(s.message().find("recent compute time 10.0"), std::string::npos) << s.ToString();
  AdmissionState patient = TwoWorkers(2, 2);
  patient.shed_wait_factor = 2.0;
  EXPECT_TRUE(Admit(patient, now, In(now, 0.2)).ok()) << "a larger factor admits the same wait";
}

TEST(Admission, ShedsARequestThatWouldFinishAfterItsDeadline) {
  const auto now = Clock::now();
  // Both busy: 5 ms wait + 10 ms compute = 15 ms, past a 12 ms deadline.
  const Status s = Admit(TwoWorkers(0, 2), now, In(now, 0.012));
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(s.message().find("ends after the deadline"), std::string::npos) << s.ToString();
  EXPECT_TRUE(Admit(TwoWorkers(0, 2), now, In(now, 0.016)).ok());
  // Free workers: the compute time alone decides.
  EXPECT_EQ(Admit(TwoWorkers(0, 0), now, In(now, 0.009)).code(), StatusCode::kResourceExhausted);
}

TEST(Admission, AFullQueueShedsWhateverTheRuleAndTheCostKnown) {
  const auto now = Clock::now();
  AdmissionState s = TwoWorkers(4, 2);
  s.shed_wait_factor = 0.0;
  s.compute_s = -1.0;
  const Status full = Admit(s, now, In(now, 10.0));
  EXPECT_EQ(full.code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(full.message(), "curbd: the request queue is full (4 waiting)");
  EXPECT_EQ(full, QueueFullError(4));
}

TEST(Admission, NothingIsShedOnTheWaitRuleBeforeACostIsKnownOrWithFactorZero) {
  const auto now = Clock::now();
  AdmissionState unknown = TwoWorkers(3, 2);
  unknown.compute_s = -1.0;
  EXPECT_TRUE(Admit(unknown, now, In(now, 0.001)).ok());
  AdmissionState off = TwoWorkers(3, 2);
  off.shed_wait_factor = 0.0;
  EXPECT_TRUE(Admit(off, now, In(now, 0.001)).ok());
}

}  // namespace
}  // namespace curb::dds
