/* SPDX-License-Identifier: LGPL-2.1-or-later */
#include "ppdproperties.h"

#include <cstring>

namespace {

/* What ppd_properties_install keeps for a class, on its GType. */
struct PropertyTable {
  const PpdProperty *entries;
  guint n;
  GObjectClass *parent_class;   /* of the class that installed the table */
};

GQuark
table_quark (void)
{
  static GQuark quark;
  if (!quark)
    quark = g_quark_from_static_string ("ppd-property-table");
  return quark;
}

/* The table of `type` or of the nearest ancestor that has one: a subclass
 * shares its parent's members. */
const PropertyTable *
table_of (GType type)
{
  for (; type; type = g_type_parent (type))
    if (auto t = static_cast < const PropertyTable * >(g_type_get_qdata (type, table_quark ())))
      return t;
  return nullptr;
}

const PpdProperty *
entry_of (GParamSpec * pspec, guint prop_id)
{
  const PropertyTable *t = table_of (pspec->owner_type);
  for (guint i = 0; t && i < t->n; i++)
    if (t->entries[i].id == prop_id)
      return &t->entries[i];
  return nullptr;
}

gpointer
member (gpointer instance, const PpdProperty & p)
{
  return G_STRUCT_MEMBER_P (instance, p.offset);
}

GParamSpec *
param_spec_new (const PpdProperty & p, GParamFlags table_flags)
{
  const GParamFlags flags = p.flags ? p.flags : table_flags;
  switch (p.type) {
    case PPD_PROPERTY_STRING:
      return g_param_spec_string (p.name, p.nick, p.blurb, p.string_default, flags);
    case PPD_PROPERTY_BOOLEAN:
    case PPD_PROPERTY_BOOL:
      return g_param_spec_boolean (p.name, p.nick, p.blurb, (gboolean) p.int_range.def, flags);
    case PPD_PROPERTY_INT:
      return g_param_spec_int (p.name, p.nick, p.blurb, (gint) p.int_range.min, (gint) p.int_range.max,
          (gint) p.int_range.def, flags);
    case PPD_PROPERTY_UINT:
      return g_param_spec_uint (p.name, p.nick, p.blurb, (guint) p.int_range.min, (guint) p.int_range.max,
          (guint) p.int_range.def, flags);
    case PPD_PROPERTY_UINT64:
      return g_param_spec_uint64 (p.name, p.nick, p.blurb, p.uint64_range.min, p.uint64_range.max,
          p.uint64_range.def, flags);
    case PPD_PROPERTY_INT64:
      return g_param_spec_int64 (p.name, p.nick, p.blurb, p.int_range.min, p.int_range.max,
          p.int_range.def, flags);
    case PPD_PROPERTY_DOUBLE:
      return g_param_spec_double (p.name, p.nick, p.blurb, p.double_range.min, p.double_range.max,
          p.double_range.def, flags);
    case PPD_PROPERTY_STRUCTURE:
      return g_param_spec_boxed (p.name, p.nick, p.blurb, GST_TYPE_STRUCTURE, flags);
    case PPD_PROPERTY_ENUM:
      return g_param_spec_enum (p.name, p.nick, p.blurb, p.enum_type (), (gint) p.int_range.def,
          flags);
  }
  g_return_val_if_reached (NULL);
}

/* Members are written through memcpy: an enum member is not a gint to
 * the compiler, and a bool is not a gboolean. */
template < typename T > void
put (gpointer instance, const PpdProperty & p, T v)
{
  memcpy (member (instance, p), &v, sizeof v);
}

template < typename T > T
take (gpointer instance, const PpdProperty & p)
{
  T v;
  memcpy (&v, member (instance, p), sizeof v);
  return v;
}

void
set_default (gpointer instance, const PpdProperty & p)
{
  if (p.offset == PPD_PROPERTY_NO_MEMBER)
    return;
  switch (p.type) {
    case PPD_PROPERTY_STRING: put (instance, p, g_strdup (p.string_default)); break;
    case PPD_PROPERTY_BOOLEAN: put (instance, p, (gboolean) p.int_range.def); break;
    case PPD_PROPERTY_BOOL: put (instance, p, p.int_range.def != 0); break;
    case PPD_PROPERTY_INT: put (instance, p, (gint) p.int_range.def); break;
    case PPD_PROPERTY_UINT: put (instance, p, (guint) p.int_range.def); break;
    case PPD_PROPERTY_UINT64: put (instance, p, p.uint64_range.def); break;
    case PPD_PROPERTY_INT64: put (instance, p, p.int_range.def); break;
    case PPD_PROPERTY_DOUBLE: put (instance, p, p.double_range.def); break;
    case PPD_PROPERTY_ENUM: put (instance, p, (gint) p.int_range.def); break;
    case PPD_PROPERTY_STRUCTURE: break;
  }
}

void
store (gpointer instance, const PpdProperty & p, const GValue * value)
{
  if (p.offset == PPD_PROPERTY_NO_MEMBER)
    return;
  switch (p.type) {
    case PPD_PROPERTY_STRING:
      g_free (take < gchar * >(instance, p));
      put (instance, p, g_value_dup_string (value));
      break;
    case PPD_PROPERTY_BOOLEAN: put (instance, p, g_value_get_boolean (value)); break;
    case PPD_PROPERTY_BOOL: put (instance, p, g_value_get_boolean (value) != FALSE); break;
    case PPD_PROPERTY_INT: put (instance, p, g_value_get_int (value)); break;
    case PPD_PROPERTY_UINT: put (instance, p, g_value_get_uint (value)); break;
    case PPD_PROPERTY_UINT64: put (instance, p, g_value_get_uint64 (value)); break;
    case PPD_PROPERTY_INT64: put (instance, p, g_value_get_int64 (value)); break;
    case PPD_PROPERTY_DOUBLE: put (instance, p, g_value_get_double (value)); break;
    case PPD_PROPERTY_ENUM: put (instance, p, g_value_get_enum (value)); break;
    case PPD_PROPERTY_STRUCTURE: break;
  }
  if (p.set_marker)
    G_STRUCT_MEMBER (gboolean, instance, p.set_marker) = TRUE;
}

void
load (gpointer instance, const PpdProperty & p, GValue * value)
{
  switch (p.type) {
    case PPD_PROPERTY_STRING: g_value_set_string (value, take < gchar * >(instance, p)); break;
    case PPD_PROPERTY_BOOLEAN: g_value_set_boolean (value, take < gboolean > (instance, p)); break;
    case PPD_PROPERTY_BOOL: g_value_set_boolean (value, take < bool > (instance, p)); break;
    case PPD_PROPERTY_INT: g_value_set_int (value, take < gint > (instance, p)); break;
    case PPD_PROPERTY_UINT: g_value_set_uint (value, take < guint > (instance, p)); break;
    case PPD_PROPERTY_UINT64: g_value_set_uint64 (value, take < guint64 > (instance, p)); break;
    case PPD_PROPERTY_INT64: g_value_set_int64 (value, take < gint64 > (instance, p)); break;
    case PPD_PROPERTY_DOUBLE: g_value_set_double (value, take < gdouble > (instance, p)); break;
    case PPD_PROPERTY_ENUM: g_value_set_enum (value, take < gint > (instance, p)); break;
    case PPD_PROPERTY_STRUCTURE: break;  /* always has a reader */
  }
}

/* Calls `copy` with the entry of `prop_id` under the object lock; warns
 * of an id the table does not have. */
template < typename Copy > void
with_entry_locked (GObject * object, guint prop_id, GParamSpec * pspec, Copy copy)
{
  const PpdProperty *p = entry_of (pspec, prop_id);
  if (!p) {
    G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
    return;
  }
  GST_OBJECT_LOCK (object);
  copy (*p);
  GST_OBJECT_UNLOCK (object);
}

}  // namespace

void
ppd_properties_finalize (GObject * object)
{
  const PropertyTable *t = table_of (G_TYPE_FROM_INSTANCE (object));
  ppd_properties_free (object);
  t->parent_class->finalize (object);
}

void
ppd_properties_install (GObjectClass * klass, const PpdProperty * table, guint n,
    GParamFlags flags)
{
  /* Once a class, kept as long as the class: never freed. */
  PropertyTable *t = g_new (PropertyTable, 1);
  t->entries = table;
  t->n = n;
  t->parent_class = G_OBJECT_CLASS (g_type_class_peek_parent (klass));
  g_type_set_qdata (G_OBJECT_CLASS_TYPE (klass), table_quark (), t);
  /* GObject wants the accessors before any property. */
  klass->set_property = ppd_properties_set_property;
  klass->get_property = ppd_properties_get_property;
  klass->finalize = ppd_properties_finalize;
  for (guint i = 0; i < n; i++)
    g_object_class_install_property (klass, table[i].id, param_spec_new (table[i], flags));
}

void
ppd_properties_init (gpointer instance)
{
  /* In an instance init the class is that of the type being initialised. */
  const PropertyTable *t = table_of (G_TYPE_FROM_INSTANCE (instance));
  for (guint i = 0; t && i < t->n; i++)
    set_default (instance, t->entries[i]);
}

void
ppd_properties_free (gpointer instance)
{
  const PropertyTable *t = table_of (G_TYPE_FROM_INSTANCE (instance));
  for (guint i = 0; t && i < t->n; i++)
    if (t->entries[i].type == PPD_PROPERTY_STRING)
      g_clear_pointer (&G_STRUCT_MEMBER (gchar *, instance, t->entries[i].offset), g_free);
}

gboolean
ppd_properties_store (GObject * object, guint prop_id, const GValue * value, GParamSpec * pspec)
{
  const PpdProperty *p = entry_of (pspec, prop_id);
  if (!p)
    return FALSE;
  store (object, *p, value);
  return TRUE;
}

void
ppd_properties_set_property (GObject * object, guint prop_id, const GValue * value,
    GParamSpec * pspec)
{
  with_entry_locked (object, prop_id, pspec, [&](const PpdProperty & p) {
        store (object, p, value);
      });
}

void
ppd_properties_get_property (GObject * object, guint prop_id, GValue * value, GParamSpec * pspec)
{
  const PpdProperty *p = entry_of (pspec, prop_id);
  if (p && p->reader) {
    p->reader (object, value);
    return;
  }
  with_entry_locked (object, prop_id, pspec, [&](const PpdProperty & p) {
        load (object, p, value);
      });
}
