// A GstHarness whose element posts to a bus of the test's own, to read the
// element's warnings and messages; torn down at scope end, assertion or not.
#pragma once

#include <gst/check/gstharness.h>
#include <gst/gst.h>

namespace ppd::test {

struct BusHarness {
  GstHarness* h;
  GstBus* bus;
  // Takes `harness` (from gst_harness_new() or gst_harness_new_parse());
  // `caps` (null: set later) are the caps it pushes.
  BusHarness(GstHarness* harness, const char* caps) : h(harness) {
    bus = gst_bus_new();
    gst_element_set_bus(h->element, bus);
    if (caps) gst_harness_set_src_caps_str(h, caps);
  }
  ~BusHarness() {
    gst_element_set_bus(h->element, nullptr);
    gst_object_unref(bus);
    gst_harness_teardown(h);
  }
  BusHarness(const BusHarness&) = delete;
  BusHarness& operator=(const BusHarness&) = delete;
};

}  // namespace ppd::test
