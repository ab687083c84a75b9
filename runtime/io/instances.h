/*
 * Instance exports for engines (FORMATS.md): the engine-neutral instance
 * list (scatter.json), Unreal T3D for UDK / UE3 and for UE4 / UE5, and USD
 * (.usda) with the terrain and one UsdGeomPointInstancer per rule.
 *
 * Every writer takes a resolved instance table (positions with the pivot
 * applied, orientations with the asset's axes, uniform scales; see
 * strata_instances_resolve in geo/scatter.h), writes text with '.' decimals
 * whatever the locale (strata_format_float), to a temporary file renamed into
 * place, and estimates its size against the memory cap first.
 *
 * Unreal conventions (FORMATS.md, as Unreal's own glTF exporter converts):
 * left-handed, Z up, centimetres: location = 100 * (x, z, y), quaternion
 * (-qx, -qz, -qy, qw), scale (sx, sz, sy); rotators from FQuat::Rotator's
 * formula, in degrees (UE4 / UE5) or in UDK's integer units, 65536 per turn,
 * floor(degrees * 65536 / 360 + 0.5) of the signed degrees in (-180, 180] (so in
 * [-32768, 32768]), as the UDK editor writes them.
 */
#ifndef STRATA_IO_INSTANCES_H
#define STRATA_IO_INSTANCES_H

#include "core/core.h"
#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct strata_export_asset {
    const char *name;
    const char *up_label;     /* "+Y", "-Z", ...: the asset's up axis as the table gave it */
    const char *align;        /* the asset's alignment note for the list ("normal", "world", ...), or NULL */
    const char *unreal;       /* UE4/5 object path "/Game/Trees/SM_Pine.SM_Pine", or NULL */
    const char *udk;          /* UDK package path "Trees.Pine.SM_Pine", or NULL */
    const char *actor_class;  /* NULL: a static mesh actor; else an actor class ("PointLight", "PlayerStart",
                                 a Blueprint "/Game/BP_Spawn.BP_Spawn_C") placed without a mesh */
    const char *root;         /* UE4/5 root component name, NULL: the class's usual one */
    double offset[4];         /* the rotation offset (x, y, z, w), for the list */
    double pivot, scale_min, scale_max;
} strata_export_asset;

typedef struct strata_instance_table {
    size_t n;
    const float *P;           /* 3 per instance, pivot applied */
    const float *N;           /* 3, the surface normal */
    const float *q;           /* 4, asset space -> world (x, y, z, w) */
    const float *scale;       /* 1, uniform */
    const int32_t *asset, *rule, *id;
    int nassets;
    const strata_export_asset *assets;
    int nrules;
    const char *const *rules;
} strata_instance_table;

/* Unreal's view of instance i: location (cm), rotator (pitch, yaw, roll degrees) and UDK units. */
void strata_unreal_transform(const float P[3], const float q[4], double loc[3], double rot[3], int32_t rot_udk[3]);

strata_status strata_write_instances_json(strata_context *ctx, const char *path, const strata_instance_table *t);
/* flavour: 0 = UDK / UE3, 1 = UE4 / UE5 */
strata_status strata_write_t3d(strata_context *ctx, const char *path, const strata_instance_table *t, int ue5);
/* The terrain (or NULL) as a Mesh with points, normals, primvars:displayColor
 * ("Cd") and primvars:st ("uv", face-varying where it is a corner attribute),
 * then one PointInstancer per rule whose prototypes are the assets it uses
 * (protos[asset]: a mesh in the asset's own space). */
strata_status strata_write_usda(strata_context *ctx, const char *path, const strata_geo *terrain,
                                const strata_instance_table *t, const strata_geo *const *protos);

#ifdef __cplusplus
}
#endif
#endif
