// Sanitizer builds only (cmake/Sanitizers.cmake links it into every executable and exports it):
// dlclose does nothing, so the Vulkan ICD (lavapipe) and the layers the loader unloads at
// vkDestroyInstance stay mapped until exit. LeakSanitizer can then name their frames, and
// tests/sanitizer/lsan.supp suppress them by module, where it would otherwise report them as
// "<unknown module>" (google/sanitizers#89). A process of ours never needs to unload one.
extern "C" int dlclose(void*) { return 0; }
