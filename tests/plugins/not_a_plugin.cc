// A shared object without the percas entry points.
extern "C" __attribute__((visibility("default"))) int some_function() { return 7; }
