// A plain-executable driver for libFuzzer-style targets, so every compiler (GCC included) and every
// sanitizer build runs them: replays the seeds and any files given, then a bounded number of
// mutated inputs (bit flips, byte edits, inserts, deletes, splices) from a fixed random seed.
//
//   <target>_runner [--runs N] [--seed S] [FILE...]
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace tactus::fuzz {

inline int run_main(int argc, char** argv, const std::vector<std::vector<std::uint8_t>>& seeds) {
  long long runs = 100000;
  std::uint64_t seed = 1;
  std::vector<std::vector<std::uint8_t>> corpus = seeds;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--runs" && i + 1 < argc) {
      runs = std::atoll(argv[++i]);
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else {
      std::ifstream in(a, std::ios::binary);
      if (!in) {
        std::fprintf(stderr, "fuzz runner: cannot read %s\n", a.c_str());
        return 2;
      }
      corpus.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
  }
  if (corpus.empty()) corpus.emplace_back();
  for (const auto& c : corpus) LLVMFuzzerTestOneInput(c.data(), c.size());
  std::mt19937_64 rng(seed);
  std::vector<std::uint8_t> buf;
  for (long long r = 0; r < runs; ++r) {
    buf = corpus[rng() % corpus.size()];
    const int edits = 1 + static_cast<int>(rng() % 8);
    for (int e = 0; e < edits; ++e) {
      const std::size_t pos = buf.empty() ? 0 : rng() % buf.size();
      switch (rng() % 7) {
        case 0:
          if (!buf.empty()) buf[pos] = static_cast<std::uint8_t>(buf[pos] ^ (1u << (rng() % 8)));
          break;
        case 1:
          if (!buf.empty()) buf[pos] = static_cast<std::uint8_t>(rng());
          break;
        case 2: buf.insert(buf.begin() + static_cast<std::ptrdiff_t>(pos), static_cast<std::uint8_t>(rng())); break;
        case 3:
          if (!buf.empty()) buf.erase(buf.begin() + static_cast<std::ptrdiff_t>(pos));
          break;
        case 4: {  // splice a piece of another input
          const auto& o = corpus[rng() % corpus.size()];
          if (o.empty()) break;
          const std::size_t from = rng() % o.size(), len = 1 + rng() % (o.size() - from);
          buf.insert(buf.begin() + static_cast<std::ptrdiff_t>(pos), o.begin() + static_cast<std::ptrdiff_t>(from),
                     o.begin() + static_cast<std::ptrdiff_t>(from + len));
          break;
        }
        case 5:
          if (buf.size() > 1) buf.resize(rng() % buf.size());
          break;
        default: {  // interesting values
          static constexpr std::uint8_t kVals[] = {0, 0xFF, 0x7F, 0x80, '<', '>', '\n', '(', ')', 'A', 'P', '9'};
          if (!buf.empty()) buf[pos] = kVals[rng() % sizeof kVals];
          break;
        }
      }
    }
    if (buf.size() > 4096) buf.resize(4096);
    LLVMFuzzerTestOneInput(buf.data(), buf.size());
  }
  std::printf("%lld mutated inputs, %zu seeds: no crash\n", runs, corpus.size());
  return 0;
}

}  // namespace tactus::fuzz
