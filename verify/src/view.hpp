#pragma once
// The sight line at the final row: rays from the eye link's origin to the target and to a
// disc of radius cone_min around it, against every body but the eye's own and the target's.

#include "dmu/verify/verify.hpp"
#include "path.hpp"
#include "scene.hpp"

namespace dmu::verify {

// The body a target is (Target::body, once targets carry one); empty: none.
template <typename T>
std::string target_body(const T& target) {
  if constexpr (requires { std::string(target.body); })
    return std::string(target.body);
  else if constexpr (requires { target.body.has_value(); })
    return target.body ? std::string(*target.body) : std::string();
  else
    return {};
}

ViewFindings check_view(const Scene& scene, const Configuration& q, std::uint64_t final_tick,
                        const VisibilityTask& task, const PathRun& path, const Options& options);

}  // namespace dmu::verify
