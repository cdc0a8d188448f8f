#include "fuzz_runner.hpp"
#include "seeds.hpp"

int main(int argc, char** argv) { return tactus::fuzz::run_main(argc, argv, tactus::fuzz::falcon_seeds()); }
