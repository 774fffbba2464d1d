#include "hil/report/sweep.hpp"

namespace hil::report {

std::string runName(const engine::ScenarioResult& result, RunNaming naming) {
  if (!naming.seed_in_names) return result.name;
  return result.name + "[seed=" + std::to_string(result.seed) + "]";
}

std::string runFileSuffix(std::uint64_t seed, RunNaming naming) {
  return naming.seed_in_names ? "-seed" + std::to_string(seed) : std::string();
}

std::size_t failedCriteria(const engine::ScenarioResult& result) {
  std::size_t n = 0;
  for (const engine::CriterionResult& c : result.criteria) n += c.passed ? 0 : 1;
  return n;
}

namespace {

// True when run a is worse than run b (module comment: broke off, then failed criteria, then
// the lower seed).
bool worse(const engine::ScenarioResult& a, const engine::ScenarioResult& b) {
  if (a.completed != b.completed) return !a.completed;
  const std::size_t fa = failedCriteria(a);
  const std::size_t fb = failedCriteria(b);
  if (fa != fb) return fa > fb;
  return a.seed < b.seed;
}

}  // namespace

std::vector<SweepGroup> groupBySweep(const std::vector<engine::ScenarioResult>& results) {
  std::vector<SweepGroup> groups;
  for (std::size_t i = 0; i < results.size(); ++i) {
    const engine::ScenarioResult& r = results[i];
    SweepGroup* group = nullptr;
    for (SweepGroup& g : groups) {
      if (g.name == r.name && g.file == r.file) group = &g;
    }
    if (group == nullptr) {
      groups.push_back({r.name, r.file, {}, 0, std::nullopt});
      group = &groups.back();
    }
    group->runs.push_back(i);
    if (r.passed()) {
      ++group->passed;
    } else if (!group->worst || worse(r, results[*group->worst])) {
      group->worst = i;
    }
  }
  return groups;
}

}  // namespace hil::report
