/* SPDX-License-Identifier: LGPL-2.1-or-later */
/* An element's plain properties, described once in a table: each entry
 * gives the name, nick and blurb, the range and default that gst-inspect-1.0
 * shows, and the member of the instance struct that holds the value. From
 * the table the class installs its properties and gets a set_property and a
 * get_property that copy between the GValue and the member under the object
 * lock, and a finalize that frees them; the instance takes the defaults in
 * its init.
 *
 * A property whose value the element keeps elsewhere or works out (a
 * statistic, a default that depends on another property) names a reader
 * instead of, or as well as, a member. One that does more when it is set
 * (passed on, refused while running) is intercepted: the element installs
 * its own set_property after ppd_properties_install, handles that id and
 * hands the others on to ppd_properties_set_property. */
#pragma once

#include <gst/gst.h>

#include <type_traits>

typedef enum {
  PPD_PROPERTY_STRING,          /* gchar *, owned by the instance */
  PPD_PROPERTY_BOOLEAN,         /* gboolean */
  PPD_PROPERTY_BOOL,            /* bool, as lib/'s option structs have */
  PPD_PROPERTY_INT,             /* gint */
  PPD_PROPERTY_UINT,            /* guint */
  PPD_PROPERTY_UINT64,          /* guint64 */
  PPD_PROPERTY_INT64,           /* gint64 */
  PPD_PROPERTY_DOUBLE,          /* gdouble */
  PPD_PROPERTY_ENUM,            /* a registered enum, stored as a gint-sized enum */
  PPD_PROPERTY_STRUCTURE,       /* a GstStructure, only read (by its reader) */
} PpdPropertyType;

/* The offset of no member: the property is only read, by its reader. */
constexpr gsize PPD_PROPERTY_NO_MEMBER = G_MAXSIZE;

/* A member's offset in the instance struct, typed by the member's own type,
 * so that an entry cannot point at a member of another type. */
template < typename T > struct PpdMember {
  gsize offset;
};
#define PPD_MEMBER(Instance, member) \
  (PpdMember < decltype (((Instance *) nullptr)->member) > { G_STRUCT_OFFSET (Instance, member) })

template < typename T > constexpr PpdMember < T >
ppd_no_member (void)
{
  return PpdMember < T > { PPD_PROPERTY_NO_MEMBER };
}

/* The usual flags: readable and writable, set before the element runs
 * (READY at the latest), or also while it plays; or with no mutability
 * said, as GObject properties are. */
constexpr GParamFlags PPD_PROPERTY_READY = (GParamFlags) (G_PARAM_READWRITE |
    G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY);
constexpr GParamFlags PPD_PROPERTY_PLAYING = (GParamFlags) (G_PARAM_READWRITE |
    G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING);
constexpr GParamFlags PPD_PROPERTY_READWRITE = (GParamFlags) (G_PARAM_READWRITE |
    G_PARAM_STATIC_STRINGS);
constexpr GParamFlags PPD_PROPERTY_READONLY = (GParamFlags) (G_PARAM_READABLE |
    G_PARAM_STATIC_STRINGS);

/* Reads a property the element keeps elsewhere or works out, taking the
 * lock it needs (not the object lock, which is not held). */
typedef void (*PpdPropertyReader) (GObject * object, GValue * value);

/* A number property's range and default. */
template < typename T > struct PpdRange {
  T min, max, def;
};

struct PpdProperty {
  guint id;
  const char *name, *nick, *blurb;
  PpdPropertyType type;
  gsize offset;
  PpdRange < gint64 > int_range;       /* boolean, int, uint, enum */
  PpdRange < guint64 > uint64_range;
  PpdRange < gdouble > double_range;
  const char *string_default;
  GType (*enum_type) (void);
  GParamFlags flags;            /* 0: the flags the table is installed with */
  gsize set_marker;             /* offset of a gboolean set TRUE when the property is; 0: none */
  PpdPropertyReader reader;     /* NULL: read from the member */

  /* This property's own flags instead of the table's. */
  constexpr PpdProperty with_flags (GParamFlags own) const {
    PpdProperty p = *this;
    p.flags = own;
    return p;
  }
  /* Sets `marker` TRUE when the property is set, so that the element can
   * tell a value chosen from the default left alone. */
  constexpr PpdProperty marking (PpdMember < gboolean > marker) const {
    PpdProperty p = *this;
    p.set_marker = marker.offset;
    return p;
  }
  /* Read with `read` instead of from the member. */
  constexpr PpdProperty read_by (PpdPropertyReader read) const {
    PpdProperty p = *this;
    p.reader = read;
    return p;
  }
};

constexpr PpdProperty
ppd_property_entry (guint id, const char *name, const char *nick, const char *blurb,
    PpdPropertyType type, gsize offset)
{
  return PpdProperty { id, name, nick, blurb, type, offset, {0, 0, 0}, {0, 0, 0}, {0, 0, 0},
    nullptr, nullptr, (GParamFlags) 0, 0, nullptr };
}

constexpr PpdProperty
ppd_property_string (guint id, const char *name, const char *nick, const char *blurb,
    PpdMember < gchar * > member, const char *def)
{
  PpdProperty p = ppd_property_entry (id, name, nick, blurb, PPD_PROPERTY_STRING, member.offset);
  p.string_default = def;
  return p;
}

/* The property type of a number member: int, uint, int64, uint64 or double. */
template < typename T > constexpr PpdPropertyType
ppd_number_type (void)
{
  static_assert (std::is_same < T, gint >::value || std::is_same < T, guint >::value ||
      std::is_same < T, gint64 >::value || std::is_same < T, guint64 >::value ||
      std::is_same < T, gdouble >::value, "a number property's member is a number");
  return std::is_same < T, gint >::value ? PPD_PROPERTY_INT :
      std::is_same < T, guint >::value ? PPD_PROPERTY_UINT :
      std::is_same < T, gint64 >::value ? PPD_PROPERTY_INT64 :
      std::is_same < T, guint64 >::value ? PPD_PROPERTY_UINT64 : PPD_PROPERTY_DOUBLE;
}

/* `T` as given, so that the range is taken in the member's type. */
template < typename T > struct PpdAsMember {
  typedef T type;
};

/* An int, uint, int64, uint64 or double property, as its member is: a
 * gboolean member is a gint, so boolean properties have their own. */
template < typename T > constexpr PpdProperty
ppd_property_number (guint id, const char *name, const char *nick, const char *blurb,
    PpdMember < T > member, typename PpdAsMember < T >::type min,
    typename PpdAsMember < T >::type max, typename PpdAsMember < T >::type def)
{
  PpdProperty p = ppd_property_entry (id, name, nick, blurb, ppd_number_type < T > (), member.offset);
  if constexpr (ppd_number_type < T > () == PPD_PROPERTY_DOUBLE)
    p.double_range = { min, max, def };
  else if constexpr (ppd_number_type < T > () == PPD_PROPERTY_UINT64)
    p.uint64_range = { min, max, def };
  else
    p.int_range = { min, max, def };
  return p;
}

/* A boolean held in a gboolean or, in lib/'s option structs, a bool. */
template < typename T > constexpr PpdProperty
ppd_property_boolean (guint id, const char *name, const char *nick, const char *blurb,
    PpdMember < T > member, gboolean def)
{
  static_assert (std::is_same < T, gboolean >::value || std::is_same < T, bool >::value,
      "a boolean property's member is a gboolean or a bool");
  PpdProperty p = ppd_property_entry (id, name, nick, blurb,
      std::is_same < T, bool >::value ? PPD_PROPERTY_BOOL : PPD_PROPERTY_BOOLEAN, member.offset);
  p.int_range = { FALSE, TRUE, def };
  return p;
}

/* A read-only GstStructure that `read` makes when asked. */
constexpr PpdProperty
ppd_property_structure (guint id, const char *name, const char *nick, const char *blurb,
    PpdPropertyReader read)
{
  return ppd_property_entry (id, name, nick, blurb, PPD_PROPERTY_STRUCTURE,
      PPD_PROPERTY_NO_MEMBER).with_flags (PPD_PROPERTY_READONLY).read_by (read);
}

/* `enum_type`: the enum's get_type function, registered with these values. */
template < typename E > constexpr PpdProperty
ppd_property_enum (guint id, const char *name, const char *nick, const char *blurb,
    PpdMember < E > member, GType (*enum_type) (void), E def)
{
  static_assert (sizeof (E) == sizeof (gint), "an enum property's member holds a gint");
  PpdProperty p = ppd_property_entry (id, name, nick, blurb, PPD_PROPERTY_ENUM, member.offset);
  p.int_range = { 0, 0, (gint) def };
  p.enum_type = enum_type;
  return p;
}

/* Installs the table's properties on `klass` with `flags` (where an entry
 * has none of its own), the generic set_property and get_property, and
 * ppd_properties_finalize as its finalize. The table must outlive the
 * class: a static one. */
void ppd_properties_install (GObjectClass * klass, const PpdProperty * table, guint n,
    GParamFlags flags);

template < gsize N > static inline void
ppd_properties_install (GObjectClass * klass, const PpdProperty (&table)[N], GParamFlags flags)
{
  ppd_properties_install (klass, table, (guint) N, flags);
}

/* From the instance's init: every member to its default. */
void ppd_properties_init (gpointer instance);
/* From the instance's finalize: frees the strings. */
void ppd_properties_free (gpointer instance);

/* The finalize of an element that holds nothing but its properties: frees
 * them and chains up to the class above the table's. */
void ppd_properties_finalize (GObject * object);

template < typename T > struct PpdOwner;
template < typename Self, typename State > struct PpdOwner < State * Self::* > {
  typedef Self self;
};

/* The finalize of an element that owns, besides its properties, the C++
 * object at `member` (&GstPpdFoo::state; deleted, null or not). */
template < auto member > void
ppd_properties_finalize_deleting (GObject * object)
{
  typedef typename PpdOwner < decltype (member) >::self Self;
  Self *self = reinterpret_cast < Self * >(object);
  delete (self->*member);
  ppd_properties_finalize (object);
}

/* GObject's set_property and get_property for the table's properties, under
 * the object lock (but for a reader's); any other id is warned about as
 * invalid. */
void ppd_properties_set_property (GObject * object, guint prop_id, const GValue * value,
    GParamSpec * pspec);
void ppd_properties_get_property (GObject * object, guint prop_id, GValue * value,
    GParamSpec * pspec);

/* The same copy with the object lock already held by the caller, for an
 * element that checks something under the same lock; FALSE when `pspec`
 * is not the table's. */
gboolean ppd_properties_store (GObject * object, guint prop_id, const GValue * value,
    GParamSpec * pspec);
