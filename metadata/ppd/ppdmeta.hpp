// Small C++ helpers over the ppd metadata C API.
// SPDX-License-Identifier: LGPL-2.1-or-later
#pragma once

#include <ppd/ppdmeta.h>

#include <cstddef>
#include <memory>
#include <string>

namespace ppd::meta {

// A view of a meta's records, so that `for (const PpdTrack& t : tracks(m))` works.
template <class T>
class Records {
 public:
  Records(T* data, std::size_t size) : data_(data), size_(size) {}
  T* begin() const { return data_; }
  T* end() const { return data_ + size_; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  T& operator[](std::size_t i) const { return data_[i]; }

 private:
  T* data_;
  std::size_t size_;
};

inline Records<PpdObject> objects(PpdObjectsMeta* m) {
  return m ? Records<PpdObject>(m->objects, m->n_objects) : Records<PpdObject>(nullptr, 0);
}
inline Records<PpdTrack> tracks(PpdTracksMeta* m) {
  return m ? Records<PpdTrack>(m->tracks, m->n_tracks) : Records<PpdTrack>(nullptr, 0);
}
inline Records<PpdEvent> events(PpdEventMeta* m) {
  return m ? Records<PpdEvent>(m->events, m->n_events) : Records<PpdEvent>(nullptr, 0);
}

// The meta of type M on a buffer, or nullptr: get<PpdTracksMeta>(buffer).
template <class M> M* get(GstBuffer* buffer);
template <> inline PpdEgoMotionMeta* get(GstBuffer* b) { return ppd_buffer_get_ego_motion_meta(b); }
template <> inline PpdObjectsMeta* get(GstBuffer* b) { return ppd_buffer_get_objects_meta(b); }
template <> inline PpdTracksMeta* get(GstBuffer* b) { return ppd_buffer_get_tracks_meta(b); }
template <> inline PpdEventMeta* get(GstBuffer* b) { return ppd_buffer_get_event_meta(b); }

// The buffer's metas as a JSON record.
inline std::string toJson(GstBuffer* buffer) {
  std::unique_ptr<gchar, decltype(&g_free)> text(ppd_buffer_metas_to_json(buffer), g_free);
  return text ? std::string(text.get()) : std::string();
}

inline const char* name(GQuark q) {
  const char* s = g_quark_to_string(q);
  return s ? s : "";
}

}  // namespace ppd::meta
