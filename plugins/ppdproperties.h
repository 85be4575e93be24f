/* SPDX-License-Identifier: LGPL-2.1-or-later */
/* Properties that are plain members of an element's instance struct, a
 * string or a double each, described once in a table: installed, set to
 * their defaults, set, read and freed from it, under the caller's lock.
 * An element with many such properties keeps one table instead of a
 * switch per accessor. */
#pragma once

#include <glib-object.h>

typedef struct {
  guint id;
  const char *name, *nick, *blurb;
  gsize offset;                 /* G_STRUCT_OFFSET of a gchar * or a gdouble */
  gboolean is_string;
  gdouble min, max, def;        /* a double's range and default */
  const char *def_string;       /* a string's default */
} PpdMemberProperty;

/* `offset`: G_STRUCT_OFFSET of the member */
#define PPD_STRING_PROPERTY(id, name, nick, blurb, offset, def) \
  { id, name, nick, blurb, offset, TRUE, 0, 0, 0, def }
#define PPD_DOUBLE_PROPERTY(id, name, nick, blurb, offset, min, max, def) \
  { id, name, nick, blurb, offset, FALSE, min, max, def, NULL }

static inline const PpdMemberProperty *
ppd_member_property_find (const PpdMemberProperty * table, gsize n, guint id)
{
  for (gsize i = 0; i < n; i++)
    if (table[i].id == id)
      return &table[i];
  return NULL;
}

static inline void
ppd_member_properties_install (GObjectClass * klass, const PpdMemberProperty * table, gsize n,
    GParamFlags flags)
{
  for (gsize i = 0; i < n; i++) {
    const PpdMemberProperty *p = &table[i];
    g_object_class_install_property (klass, p->id, p->is_string ?
        g_param_spec_string (p->name, p->nick, p->blurb, p->def_string, flags) :
        g_param_spec_double (p->name, p->nick, p->blurb, p->min, p->max, p->def, flags));
  }
}

static inline void
ppd_member_properties_init (gpointer instance, const PpdMemberProperty * table, gsize n)
{
  for (gsize i = 0; i < n; i++) {
    if (table[i].is_string)
      G_STRUCT_MEMBER (gchar *, instance, table[i].offset) = g_strdup (table[i].def_string);
    else
      G_STRUCT_MEMBER (gdouble, instance, table[i].offset) = table[i].def;
  }
}

static inline void
ppd_member_properties_free (gpointer instance, const PpdMemberProperty * table, gsize n)
{
  for (gsize i = 0; i < n; i++)
    if (table[i].is_string)
      g_clear_pointer (&G_STRUCT_MEMBER (gchar *, instance, table[i].offset), g_free);
}

/* FALSE when `id` is not in the table. */
static inline gboolean
ppd_member_property_set (gpointer instance, const PpdMemberProperty * table, gsize n, guint id,
    const GValue * value)
{
  const PpdMemberProperty *p = ppd_member_property_find (table, n, id);
  if (!p)
    return FALSE;
  if (p->is_string) {
    gchar **member = &G_STRUCT_MEMBER (gchar *, instance, p->offset);
    g_free (*member);
    *member = g_value_dup_string (value);
  } else {
    G_STRUCT_MEMBER (gdouble, instance, p->offset) = g_value_get_double (value);
  }
  return TRUE;
}

static inline gboolean
ppd_member_property_get (gpointer instance, const PpdMemberProperty * table, gsize n, guint id,
    GValue * value)
{
  const PpdMemberProperty *p = ppd_member_property_find (table, n, id);
  if (!p)
    return FALSE;
  if (p->is_string)
    g_value_set_string (value, G_STRUCT_MEMBER (gchar *, instance, p->offset));
  else
    g_value_set_double (value, G_STRUCT_MEMBER (gdouble, instance, p->offset));
  return TRUE;
}
