// `probebake_cache_writer DIR FIRST`: stores results FIRST, FIRST+1, ... into the result cache in
// DIR until it is killed (the crash test SIGKILLs it at random points). Result i has three
// outputs "r<i>_<j>" whose bytes ExpectedBytes(i, j) regenerates, so a reader can tell an intact
// entry from a damaged one. Prints nothing; exits 2 on a usage error, 1 on a store error.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "cache/result_cache.h"
#include "cache_writer_data.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: probebake_cache_writer DIR FIRST\n");
    return 2;
  }
  try {
    probebake::cache::ResultCache cache(argv[1], 0);
    for (long i = std::atol(argv[2]);; ++i) {
      std::vector<probebake::cache::CachedFile> files;
      for (int j = 0; j < 3; ++j) {
        auto bytes = std::make_shared<const std::string>(probebake::it::ExpectedBytes(i, j));
        files.push_back(
            {probebake::it::OutputName(i, j), probebake::cache::DigestOf(*bytes), bytes});
      }
      cache.Store(probebake::it::WriterKey(i), files);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "probebake_cache_writer: %s\n", e.what());
    return 1;
  }
}
