#include "contract/face_files.h"

#include <algorithm>
#include <array>
#include <filesystem>

namespace probebake::contract {

namespace fs = std::filesystem;

std::vector<std::string> ProbeFiles(const std::string& probe) {
  std::error_code ec;
  if (!fs::is_directory(probe, ec)) {
    if (!fs::exists(probe, ec)) throw BadInputError(probe + ": no such file");
    return {probe};
  }
  static const std::array<std::array<const char*, 3>, 6> kNames = {{{"px", "posx", "+x"},
                                                                    {"nx", "negx", "-x"},
                                                                    {"py", "posy", "+y"},
                                                                    {"ny", "negy", "-y"},
                                                                    {"pz", "posz", "+z"},
                                                                    {"nz", "negz", "-z"}}};
  std::vector<std::string> out(6);
  for (const auto& entry : fs::directory_iterator(probe, ec)) {
    if (!entry.is_regular_file()) continue;
    std::string stem = entry.path().stem().string();
    std::transform(stem.begin(), stem.end(), stem.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    for (int f = 0; f < 6; ++f)
      for (const char* n : kNames[f])
        if (stem == n) out[f] = entry.path().string();
  }
  if (ec) throw BadInputError(probe + ": cannot list: " + ec.message());
  for (int f = 0; f < 6; ++f) {
    if (out[f].empty()) {
      throw BadInputError(probe + ": no face file named " + kNames[f][0] + ".*, " + kNames[f][1] +
                          ".* or " + kNames[f][2] + ".*");
    }
  }
  return out;
}

}  // namespace probebake::contract
