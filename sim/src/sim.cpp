// tactus::sim: the twins live in their own files; this unit anchors the library.
namespace tactus::sim {
int sim_library_anchor() noexcept { return 0; }
}  // namespace tactus::sim
