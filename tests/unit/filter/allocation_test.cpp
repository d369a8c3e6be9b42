// The filters' time and measurement updates allocate nothing on the heap for a model with the
// in-place interface (concepts.hpp) and diagnostics off; with diagnostics on the two copies
// into the UpdateResult are the only allocations. malloc and friends are interposed in this
// test executable (glibc's __libc_* entry points do the work) so that Eigen's aligned_malloc
// is counted as well as operator new. Under AddressSanitizer, which owns malloc, the
// interposition is left out and the test skipped.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <type_traits>

#include "tagnav/filter/ekf.hpp"
#include "tagnav/filter/ukf.hpp"
#include "unit/filter/test_models.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define TAGNAV_TEST_COUNTS_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer)
#define TAGNAV_TEST_COUNTS_MALLOC 0
#endif
#endif
#if !defined(TAGNAV_TEST_COUNTS_MALLOC) && defined(__GLIBC__)
#define TAGNAV_TEST_COUNTS_MALLOC 1
#endif
#if !defined(TAGNAV_TEST_COUNTS_MALLOC)
#define TAGNAV_TEST_COUNTS_MALLOC 0
#endif

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

#if TAGNAV_TEST_COUNTS_MALLOC
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);

void* malloc(std::size_t size) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  *out = __libc_memalign(alignment, size);
  return *out != nullptr ? 0 : 12;  // ENOMEM
}
void free(void* p) noexcept { __libc_free(p); }
}
#endif

namespace tagnav::filter {
namespace {

using testing::Unicycle;

// RangeAndHeading (test_models.hpp) with the in-place interface the filters use to keep an
// update on the stack; `beacons` ranges then the heading.
struct InPlaceRangesAndHeading {
  std::array<Eigen::Vector2d, 3> beacons = {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(10.0, 0.0),
                                            Eigen::Vector2d(0.0, 10.0)};
  int ranges = 3;  // 0..3 beacons used
  double range_sigma = 0.5;
  double heading_sigma = 0.05;
  Eigen::Index size() const { return ranges + 1; }
  bool is_angle(Eigen::Index row) const { return row == ranges; }
  void predict_into(const Vector<3>& x, Eigen::Ref<Eigen::VectorXd> z) const {
    for (int i = 0; i < ranges; ++i) z(i) = (x.head<2>() - beacons[i]).norm();
    z(ranges) = x(2);
  }
  void noise_into(Eigen::Ref<Eigen::MatrixXd> R) const {
    R.setZero();
    for (int i = 0; i < ranges; ++i) R(i, i) = range_sigma * range_sigma;
    R(ranges, ranges) = heading_sigma * heading_sigma;
  }
  void jacobian_into(const Vector<3>& x, Eigen::Ref<MeasurementJacobian<3>> H) const {
    H.setZero();
    for (int i = 0; i < ranges; ++i) {
      const Eigen::Vector2d d = x.head<2>() - beacons[i];
      H.block<1, 2>(i, 0) = d.transpose() / d.norm();
    }
    H(ranges, 2) = 1.0;
  }
  Eigen::VectorXd predict(const Vector<3>& x) const {
    Eigen::VectorXd z(size());
    predict_into(x, z);
    return z;
  }
  Eigen::MatrixXd noise() const {
    Eigen::MatrixXd R(size(), size());
    noise_into(R);
    return R;
  }
  MeasurementJacobian<3> jacobian(const Vector<3>& x) const {
    MeasurementJacobian<3> H(size(), 3);
    jacobian_into(x, H);
    return H;
  }
};

template <typename Filter>
class Allocations : public ::testing::Test {};
using Filters = ::testing::Types<Ekf<Unicycle>, Ukf<Unicycle>>;
TYPED_TEST_SUITE(Allocations, Filters);

template <typename Filter>
auto options(bool diagnostics, double gate) {
  if constexpr (std::is_same_v<Filter, Ekf<Unicycle>>) {
    EkfOptions o;
    o.diagnostics = diagnostics;
    o.gate_probability = gate;
    return o;
  } else {
    UkfOptions o;
    o.diagnostics = diagnostics;
    o.gate_probability = gate;
    return o;
  }
}

// Heap allocations of 20 predict + update steps (stacks of 1 to 4 rows: the exact-size paths).
template <typename Filter>
long allocations_of_steps(Filter& filter) {
  InPlaceRangesAndHeading sensor;
  const Eigen::Vector2d u(1.0, 0.05);
  Eigen::Matrix<double, 4, 1> z;
  bool all_applied = true;
  const long before = g_allocations.load();
  for (int k = 0; k < 20; ++k) {
    sensor.ranges = k % 4;
    all_applied &= filter.predict(u, 0.1).ok();
    sensor.predict_into(filter.state(), z.head(sensor.size()));  // a consistent reading
    z(0) += 0.01;
    all_applied &= filter.update(sensor, z.head(sensor.size())).applied();
  }
  const long count = g_allocations.load() - before;
  EXPECT_TRUE(all_applied);
  return count;
}

TYPED_TEST(Allocations, PredictAndUpdateAllocateNothingWithoutDiagnostics) {
  if (!TAGNAV_TEST_COUNTS_MALLOC) GTEST_SKIP() << "malloc not interposed (sanitizer build)";
  const Vector<3> x0(3.0, 4.0, 0.3);
  for (const double gate : {0.0, 0.9999}) {  // the gate needs the NIS, not the copies
    TypeParam filter(Unicycle{}, x0, Matrix<3>::Identity() * 0.1, options<TypeParam>(false, gate));
    EXPECT_EQ(allocations_of_steps(filter), 0) << "gate " << gate;
  }
}

TYPED_TEST(Allocations, DiagnosticsAreTheOnlyAllocations) {
  if (!TAGNAV_TEST_COUNTS_MALLOC) GTEST_SKIP() << "malloc not interposed (sanitizer build)";
  const Vector<3> x0(3.0, 4.0, 0.3);
  TypeParam filter(Unicycle{}, x0, Matrix<3>::Identity() * 0.1, options<TypeParam>(true, 0.0));
  // Two copies (innovation, S) per update, freed with the result: the counter does count.
  EXPECT_EQ(allocations_of_steps(filter), 2 * 20);
}

TYPED_TEST(Allocations, DiagnosticsOnlyWhenAsked) {
  const Vector<3> x0(3.0, 4.0, 0.3);
  InPlaceRangesAndHeading sensor;
  Eigen::Vector4d z;
  sensor.predict_into(x0, z);
  z(0) += 0.2;
  TypeParam quiet(Unicycle{}, x0, Matrix<3>::Identity() * 0.1, options<TypeParam>(false, 0.0));
  const UpdateResult none = quiet.update(sensor, z);
  ASSERT_TRUE(none.applied());
  EXPECT_EQ(none.nis, 0.0);
  EXPECT_FALSE(none.diagnostics.has_value());
  TypeParam gated(Unicycle{}, x0, Matrix<3>::Identity() * 0.1, options<TypeParam>(false, 0.99));
  const UpdateResult nis_only = gated.update(sensor, z);
  ASSERT_TRUE(nis_only.applied());
  EXPECT_GT(nis_only.nis, 0.0);
  EXPECT_FALSE(nis_only.diagnostics.has_value());
  TypeParam full(Unicycle{}, x0, Matrix<3>::Identity() * 0.1, options<TypeParam>(true, 0.0));
  const UpdateResult all = full.update(sensor, z);
  ASSERT_TRUE(all.applied());
  EXPECT_EQ(all.nis, nis_only.nis);  // same arithmetic, asked for differently
  ASSERT_TRUE(all.diagnostics.has_value());
  ASSERT_EQ(all.diagnostics->innovation.size(), 4);
  EXPECT_GT(all.diagnostics->innovation(0), 0.1);           // the range read 0.2 m long
  EXPECT_NEAR(all.diagnostics->innovation(3), 0.0, 1e-12);  // the heading read exactly
  EXPECT_EQ(all.diagnostics->innovation_covariance.rows(), 4);
  // Asking changes nothing in the estimate.
  EXPECT_EQ(full.state(), quiet.state());
  EXPECT_EQ(full.covariance(), quiet.covariance());
}

}  // namespace
}  // namespace tagnav::filter
