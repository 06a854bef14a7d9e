// law-test-bad-weights CONFIG NAN_OUT ARCH_OUT: two weights blobs an actor of
// CONFIG's policy must refuse, for tests/service/actor_hostile_test.sh to send:
// the policy's own architecture with every value NaN, and the architecture with
// twice the GRU size. Exit 0, or 1 with the error.
#include <cstdio>

#include "common/config/train_config.h"
#include "common/core/fileio.h"
#include "common/policy/policy.h"

namespace {

law::core::Status Run(const char* config, const char* nan_out, const char* arch_out) {
  LAW_ASSIGN_OR_RETURN(auto cfg, law::config::TrainConfig::FromFile(config, {}));
  law::policy::PolicyConfig own = cfg.policy.ForImport();
  LAW_ASSIGN_OR_RETURN(auto p, law::policy::Policy::Create(own, 1));
  LAW_ASSIGN_OR_RETURN(std::string nan, law::policy::NonFiniteWeights(p->ExportWeights()));
  LAW_RETURN_IF_ERROR(law::core::WriteFileAtomic(nan_out, nan));
  law::policy::PolicyConfig other = own;
  other.hidden *= 2;
  LAW_ASSIGN_OR_RETURN(auto q, law::policy::Policy::Create(other, 1));
  return law::core::WriteFileAtomic(arch_out, q->ExportWeights());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s CONFIG NAN_OUT ARCH_OUT\n", argv[0]);
    return 2;
  }
  if (auto st = Run(argv[1], argv[2], argv[3]); !st.ok()) {
    std::fprintf(stderr, "law-test-bad-weights: %s\n", st.ToString().c_str());
    return 1;
  }
  return 0;
}
