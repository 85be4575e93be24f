/* ppd metadata: shared value types.
 * SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include <glib.h>

G_BEGIN_DECLS

/**
 * PpdObjectClass:
 * @PPD_OBJECT_CLASS_NONE: no class; as an event cause: no external cause
 * @PPD_OBJECT_CLASS_PEDESTRIAN: a person on foot
 * @PPD_OBJECT_CLASS_VEHICLE: a motor vehicle, see #PpdVehicleType
 * @PPD_OBJECT_CLASS_CYCLIST: a person on a bicycle or motorbike
 *
 * What a detected or tracked object is.
 */
typedef enum {
  PPD_OBJECT_CLASS_NONE = 0,
  PPD_OBJECT_CLASS_PEDESTRIAN = 1,
  PPD_OBJECT_CLASS_VEHICLE = 2,
  PPD_OBJECT_CLASS_CYCLIST = 3,
} PpdObjectClass;

/**
 * PpdVehicleType:
 * @PPD_VEHICLE_TYPE_NONE: not a vehicle, or the subtype is unknown
 * @PPD_VEHICLE_TYPE_CAR: a car or van
 * @PPD_VEHICLE_TYPE_BUS: a bus
 * @PPD_VEHICLE_TYPE_TRUCK: a truck
 *
 * The subtype of a %PPD_OBJECT_CLASS_VEHICLE.
 */
typedef enum {
  PPD_VEHICLE_TYPE_NONE = 0,
  PPD_VEHICLE_TYPE_CAR = 1,
  PPD_VEHICLE_TYPE_BUS = 2,
  PPD_VEHICLE_TYPE_TRUCK = 3,
} PpdVehicleType;

/**
 * PpdTrackState:
 * @PPD_TRACK_STATE_TENTATIVE: seen too few times to be trusted yet
 * @PPD_TRACK_STATE_CONFIRMED: an established track, updated this frame
 * @PPD_TRACK_STATE_LOST: not seen lately; its position is a prediction. A lost
 *   track that has left the picture (passed beside or behind the car) is
 *   still listed for a while with its predicted road position and an empty
 *   box (@w and @h 0)
 *
 * Life cycle of a track. Removed tracks are simply no longer listed.
 */
typedef enum {
  PPD_TRACK_STATE_TENTATIVE = 0,
  PPD_TRACK_STATE_CONFIRMED = 1,
  PPD_TRACK_STATE_LOST = 2,
} PpdTrackState;

/**
 * PPD_META_ERROR:
 *
 * Error domain of the metadata library (JSON parsing).
 */
#define PPD_META_ERROR (ppd_meta_error_quark ())

/**
 * PpdMetaError:
 * @PPD_META_ERROR_SYNTAX: the text is not JSON
 * @PPD_META_ERROR_VERSION: the record has no version, or one newer than this library reads
 * @PPD_META_ERROR_INVALID: well-formed JSON that is not a valid record (wrong type, bad value)
 *
 * Why a JSON record could not be read.
 */
typedef enum {
  PPD_META_ERROR_SYNTAX,
  PPD_META_ERROR_VERSION,
  PPD_META_ERROR_INVALID,
} PpdMetaError;

GQuark ppd_meta_error_quark (void);

/* The vocabulary's public names: the nicks of the enums' GTypes
 * ("pedestrian", "bus", ...), "none" for a value they lack. */
const gchar *ppd_object_class_get_nick (PpdObjectClass object_class);
PpdObjectClass ppd_object_class_from_nick (const gchar *nick);
const gchar *ppd_vehicle_type_get_nick (PpdVehicleType vehicle_type);

G_END_DECLS
