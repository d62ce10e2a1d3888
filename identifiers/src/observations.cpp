#include "pmcal/observations.hpp"

namespace pmcal {

std::vector<const Sample*> select(const std::vector<Sample>& samples, std::string_view set) {
  std::vector<const Sample*> out;
  for (const Sample& s : samples)
    if (s.set == set) out.push_back(&s);
  return out;
}

}  // namespace pmcal
