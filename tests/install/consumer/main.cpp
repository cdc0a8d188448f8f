#include <tactus/core/mesh.hpp>
#include <tactus/core/triple_buffer.hpp>
#include <tactus/runtime/rt_thread.hpp>

#include <iostream>

int main() {
  tactus::TripleBuffer<int> tb(0);
  tb.write(7);
  const auto torus = tactus::make_torus(0.5, 0.15, 30, 10);
  std::cout << "value=" << tb.read() << " triangles=" << torus.triangle_count()
            << " scheduling=" << tactus::runtime::current_scheduling() << "\n";
  return tb.read() == 7 ? 0 : 1;
}
