/* Instance exports: scatter.json, T3D (UDK and UE5) and USD (see instances.h). */
#include "io/instances.h"
#include "io/io.h"
#include "io/json.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define RAD2DEG (180.0 / 3.14159265358979323846)

/* ---- Unreal ---- */
/* FQuat::Rotator (FORMATS.md), on Unreal's quaternion (X, Y, Z, W). */
static void quat_to_rotator(const double q[4], double rot[3]) {
    double X = q[0], Y = q[1], Z = q[2], W = q[3];
    double t = Z * X - W * Y, yy = 2 * (W * Z + X * Y), yx = 1 - 2 * (Y * Y + Z * Z);
    double yaw = atan2(yy, yx) * RAD2DEG, pitch, roll;
    if (t < -0.4999995) {
        pitch = -90;
        roll = -yaw - 2 * atan2(X, W) * RAD2DEG;
    } else if (t > 0.4999995) {
        pitch = 90;
        roll = yaw - 2 * atan2(X, W) * RAD2DEG;
    } else {
        pitch = asin(2 * t) * RAD2DEG;
        roll = atan2(-2 * (W * X + Y * Z), 1 - 2 * (X * X + Y * Y)) * RAD2DEG;
    }
    /* FRotator::NormalizeAxis: into (-180, 180] */
    roll = fmod(roll, 360.0);
    if (roll > 180) roll -= 360;
    if (roll <= -180) roll += 360;
    rot[0] = pitch + 0.0; rot[1] = yaw + 0.0; rot[2] = roll + 0.0; /* no -0 in the files */
}

static int32_t udk_units(double deg) {
    double d = fmod(deg, 360.0);
    if (d > 180) d -= 360;
    if (d <= -180) d += 360;
    return (int32_t)floor(d * 65536.0 / 360.0 + 0.5); /* halves round up */
}

void strata_unreal_transform(const float P[3], const float q[4], double loc[3], double rot[3], int32_t rot_udk[3]) {
    loc[0] = 100.0 * P[0]; loc[1] = 100.0 * P[2]; loc[2] = 100.0 * P[1];
    double qu[4] = {-(double)q[0], -(double)q[2], -(double)q[1], (double)q[3]};
    quat_to_rotator(qu, rot);
    /* the units of the degrees as written (float32), so the two columns agree */
    for (int k = 0; k < 3; k++) rot_udk[k] = udk_units((double)(float)rot[k]);
}

/* ---- text helpers ---- */
static void put_f(strata_strbuf *b, double v) { strata_strbuf_float(b, (float)v); }
static void put_vec(strata_strbuf *b, const char *open, const double *v, int n, const char *close) {
    strata_strbuf_puts(b, open);
    for (int k = 0; k < n; k++) {
        if (k) strata_strbuf_puts(b, ", ");
        put_f(b, v[k]);
    }
    strata_strbuf_puts(b, close);
}
static void put_vecf(strata_strbuf *b, const char *open, const float *v, int n, const char *close) {
    double d[4];
    for (int k = 0; k < n; k++) d[k] = v[k];
    put_vec(b, open, d, n, close);
}

static strata_status write_buffer(strata_context *ctx, const char *path, strata_strbuf *b) {
    if (b->failed) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path);
    strata_outfile f;
    strata_status s = strata_outfile_open(ctx, &f, path);
    if (s) return s;
    for (size_t done = 0; done < b->len && !f.error;) {
        if ((s = strata_check_stop(ctx, path))) { strata_outfile_abort(&f); return s; }
        size_t k = b->len - done < STRATA_IO_CHUNK ? b->len - done : STRATA_IO_CHUNK;
        strata_outfile_write(&f, b->data + done, k);
        done += k;
    }
    return strata_outfile_commit(ctx, &f);
}

static int cmp_i32(const void *a, const void *b) {
    int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
    return (x > y) - (x < y);
}

static strata_status check_table(strata_context *ctx, const char *path, const strata_instance_table *t, double per) {
    strata_status s_check;
    for (size_t i = 0; i < t->n; i++) {
        if (t->asset[i] < 0 || t->asset[i] >= t->nassets)
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: instance %zu has asset %d, not in the asset table", path, i, t->asset[i]);
        if (t->rule[i] < 0 || t->rule[i] >= t->nrules)
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: instance %zu has rule %d, not among the rule names", path, i, t->rule[i]);
        for (int k = 0; k < 3; k++) {
            if (!isfinite(t->P[3 * i + k]) || !isfinite(t->N[3 * i + k]))
                return strata_fail(ctx, STRATA_ERR_INVALID, "%s: instance %zu has a NaN or Inf; not written", path, i);
            /* Unreal's centimetres are 100 x the metres: they must still be a float */
            if (fabs((double)t->P[3 * i + k]) > 1e36)
                return strata_fail(ctx, STRATA_ERR_INVALID,
                                   "%s: instance %zu lies at %g m, beyond what Unreal's centimetres can hold as a float; not written",
                                   path, i, (double)t->P[3 * i + k]);
        }
        if (!isfinite(t->scale[i]) || t->scale[i] <= 0)
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: instance %zu has scale %g (a number > 0 is needed)", path, i, (double)t->scale[i]);
    }
    /* ids name actors and must be unique: a sorted copy finds a repeat */
    if (t->n > 1) {
        if ((s_check = strata_check_memory(ctx, path, (double)t->n * 4, NULL))) return s_check;
        int32_t *ids = strata_malloc(t->n * sizeof *ids);
        if (!ids) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path);
        memcpy(ids, t->id, t->n * sizeof *ids);
        qsort(ids, t->n, sizeof *ids, cmp_i32);
        for (size_t i = 1; i < t->n; i++)
            if (ids[i] == ids[i - 1]) {
                int32_t d = ids[i];
                strata_free(ids);
                return strata_fail(ctx, STRATA_ERR_INVALID, "%s: two instances have id %d (ids name the actors; "
                                   "S.merge_instances renumbers them)", path, (int)d);
            }
        strata_free(ids);
    }
    return strata_check_memory(ctx, path, (double)t->n * per + 65536, NULL);
}

/* ---- scatter.json ---- */
strata_status strata_write_instances_json(strata_context *ctx, const char *path, const strata_instance_table *t) {
    strata_status s = check_table(ctx, path, t, 600);
    if (s) return s;
    strata_strbuf b;
    strata_strbuf_init(&b);
    strata_strbuf_puts(&b, "{\"format\": \"strata.instances\", \"version\": 1, \"units\": \"m\", \"up\": \"+Y\", "
                           "\"handedness\": \"right\",\n \"assets\": {");
    for (int a = 0; a < t->nassets; a++) {
        const strata_export_asset *x = t->assets + a;
        strata_strbuf_puts(&b, a ? ",\n  " : "\n  ");
        strata_strbuf_json_string(&b, x->name);
        strata_strbuf_puts(&b, ": {\"up\": ");
        strata_strbuf_json_string(&b, x->up_label ? x->up_label : "+Y");
        if (x->align) { strata_strbuf_puts(&b, ", \"align\": "); strata_strbuf_json_string(&b, x->align); }
        if (x->unreal) { strata_strbuf_puts(&b, ", \"unreal\": "); strata_strbuf_json_string(&b, x->unreal); }
        if (x->udk) { strata_strbuf_puts(&b, ", \"udk\": "); strata_strbuf_json_string(&b, x->udk); }
        if (x->actor_class) { strata_strbuf_puts(&b, ", \"class\": "); strata_strbuf_json_string(&b, x->actor_class); }
        /* what turns the model into the asset whose `up` the instances align */
        if (x->offset[0] || x->offset[1] || x->offset[2] || x->offset[3] != 1) put_vec(&b, ", \"rotate\": [", x->offset, 4, "]");
        if (x->pivot) { strata_strbuf_puts(&b, ", \"pivot\": "); put_f(&b, x->pivot); }
        if (x->scale_min != 1 || x->scale_max != 1) {
            double sc[2] = {x->scale_min, x->scale_max};
            put_vec(&b, ", \"scale\": [", sc, 2, "]");
        }
        strata_strbuf_puts(&b, "}");
    }
    strata_strbuf_puts(&b, "},\n \"instances\": [");
    for (size_t i = 0; i < t->n; i++) {
        if ((i & 0x3fff) == 0x3fff && (s = strata_check_stop(ctx, path))) goto done;
        const float *P = t->P + 3 * i, *q = t->q + 4 * i;
        double loc[3], rot[3];
        int32_t udk[3];
        strata_unreal_transform(P, q, loc, rot, udk);
        strata_strbuf_printf(&b, "%s\n  {\"id\": %d, \"rule\": ", i ? "," : "", (int)t->id[i]);
        strata_strbuf_json_string(&b, t->rules[t->rule[i]]);
        strata_strbuf_puts(&b, ", \"asset\": ");
        strata_strbuf_json_string(&b, t->assets[t->asset[i]].name);
        put_vecf(&b, ", \"position\": [", P, 3, "]");
        put_vecf(&b, ", \"normal\": [", t->N + 3 * i, 3, "]");
        put_vecf(&b, ", \"orientation\": [", q, 4, "]");
        float sc[3] = {t->scale[i], t->scale[i], t->scale[i]};
        put_vecf(&b, ", \"scale\": [", sc, 3, "]");
        put_vec(&b, ", \"unreal\": {\"location\": [", loc, 3, "]");
        put_vec(&b, ", \"rotation\": [", rot, 3, "]");
        strata_strbuf_printf(&b, ", \"rotation_udk\": [%d, %d, %d]}}", (int)udk[0], (int)udk[1], (int)udk[2]);
    }
    strata_strbuf_puts(&b, "\n ]}\n");
    s = write_buffer(ctx, path, &b);
done:
    strata_strbuf_free(&b);
    return s;
}

/* ---- T3D ---- */
/* A T3D object name: letters, digits and '_' (others become '_'). */
static void t3d_name(char *out, size_t cap, const char *s) {
    size_t k = 0;
    for (; s[k] && k + 1 < cap; k++) {
        char c = s[k];
        out[k] = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ? c : '_';
    }
    out[k] = 0;
    if (!k) snprintf(out, cap, "Actor");
}

/* the class name an actor line needs: UE5 wants a script path for engine classes */
static void ue5_class(char *out, size_t cap, const char *cls) {
    if (!cls) snprintf(out, cap, "/Script/Engine.StaticMeshActor");
    else if (cls[0] == '/') snprintf(out, cap, "%s", cls);
    else snprintf(out, cap, "/Script/Engine.%s", cls);
}
static const char *ue5_root(const strata_export_asset *x) {
    if (x->root) return x->root;
    if (!x->actor_class) return "StaticMeshComponent0";
    if (!strcmp(x->actor_class, "PointLight") || !strcmp(x->actor_class, "SpotLight")) return "LightComponent0";
    if (!strcmp(x->actor_class, "PlayerStart")) return "CollisionCapsule";
    return "DefaultSceneRoot";
}

strata_status strata_write_t3d(strata_context *ctx, const char *path, const strata_instance_table *t, int ue5) {
    strata_status s = check_table(ctx, path, t, 1200);
    if (s) return s;
    strata_strbuf b;
    strata_strbuf_init(&b);
    strata_strbuf_puts(&b, "Begin Map\n   Begin Level\n");
    for (size_t i = 0; i < t->n; i++) {
        if ((i & 0x3fff) == 0x3fff && (s = strata_check_stop(ctx, path))) goto done;
        const strata_export_asset *x = t->assets + t->asset[i];
        double loc[3], rot[3];
        int32_t udk[3];
        strata_unreal_transform(t->P + 3 * i, t->q + 4 * i, loc, rot, udk);
        double sc = t->scale[i];
        char base[96], name[128];
        t3d_name(base, sizeof base, x->actor_class ? (x->actor_class[0] == '/' ? x->name : x->actor_class) : x->name);
        snprintf(name, sizeof name, "%s_%d", base, (int)t->id[i]);
        if (!ue5) {
            const char *cls = x->actor_class ? x->actor_class : "StaticMeshActor";
            strata_strbuf_printf(&b, "      Begin Actor Class=%s Name=%s Archetype=%s'Engine.Default__%s'\n", cls, name, cls, cls);
            if (!x->actor_class) {
                strata_strbuf_puts(&b, "         Begin Object Class=StaticMeshComponent Name=StaticMeshComponent0 "
                                       "ObjName=StaticMeshComponent_0 Archetype=StaticMeshComponent'Engine.Default__"
                                       "StaticMeshActor:StaticMeshComponent0'\n");
                strata_strbuf_printf(&b, "            StaticMesh=StaticMesh'%s'\n", x->udk ? x->udk : x->name);
                strata_strbuf_puts(&b, "         End Object\n"
                                       "         StaticMeshComponent=StaticMeshComponent'StaticMeshComponent_0'\n"
                                       "         Components(0)=StaticMeshComponent'StaticMeshComponent_0'\n"
                                       "         CollisionComponent=StaticMeshComponent'StaticMeshComponent_0'\n");
            }
            put_vec(&b, "         Location=(X=", loc, 1, "");
            put_vec(&b, ",Y=", loc + 1, 1, "");
            put_vec(&b, ",Z=", loc + 2, 1, ")\n");
            strata_strbuf_printf(&b, "         Rotation=(Pitch=%d,Yaw=%d,Roll=%d)\n", (int)udk[0], (int)udk[1], (int)udk[2]);
            strata_strbuf_puts(&b, "         DrawScale3D=(X=");
            put_f(&b, sc); strata_strbuf_puts(&b, ",Y="); put_f(&b, sc); strata_strbuf_puts(&b, ",Z="); put_f(&b, sc);
            strata_strbuf_printf(&b, ")\n         Tag=\"%s\"\n      End Actor\n", t->rules[t->rule[i]]);
        } else {
            char cls[512];
            ue5_class(cls, sizeof cls, x->actor_class);
            const char *root = ue5_root(x);
            strata_strbuf_printf(&b, "      Begin Actor Class=%s Name=%s\n", cls, name);
            if (!x->actor_class)
                strata_strbuf_printf(&b, "         Begin Object Class=/Script/Engine.StaticMeshComponent Name=\"%s\" "
                                         "Archetype=StaticMeshComponent'/Script/Engine.Default__StaticMeshActor:%s'\n"
                                         "         End Object\n", root, root);
            strata_strbuf_printf(&b, "         Begin Object Name=\"%s\"\n", root);
            if (!x->actor_class) strata_strbuf_printf(&b, "            StaticMesh=StaticMesh'%s'\n", x->unreal ? x->unreal : x->name);
            put_vec(&b, "            RelativeLocation=(X=", loc, 1, "");
            put_vec(&b, ",Y=", loc + 1, 1, "");
            put_vec(&b, ",Z=", loc + 2, 1, ")\n");
            put_vec(&b, "            RelativeRotation=(Pitch=", rot, 1, "");
            put_vec(&b, ",Yaw=", rot + 1, 1, "");
            put_vec(&b, ",Roll=", rot + 2, 1, ")\n");
            strata_strbuf_puts(&b, "            RelativeScale3D=(X=");
            put_f(&b, sc); strata_strbuf_puts(&b, ",Y="); put_f(&b, sc); strata_strbuf_puts(&b, ",Z="); put_f(&b, sc);
            strata_strbuf_puts(&b, ")\n         End Object\n");
            if (!x->actor_class) strata_strbuf_printf(&b, "         StaticMeshComponent=\"%s\"\n", root);
            strata_strbuf_printf(&b, "         RootComponent=\"%s\"\n         ActorLabel=\"%s\"\n", root, name);
            strata_strbuf_printf(&b, "         FolderPath=\"strata/%s\"\n      End Actor\n", t->rules[t->rule[i]]);
        }
    }
    strata_strbuf_puts(&b, "   End Level\n");
    if (!ue5) strata_strbuf_puts(&b, "Begin Surface\nEnd Surface\n");
    strata_strbuf_puts(&b, "End Map\n");
    s = write_buffer(ctx, path, &b);
done:
    strata_strbuf_free(&b);
    return s;
}

/* ---- USD ---- */
/* Unique names within one scope: a name already taken gets _2, _3, ... */
typedef struct name_set { char (*names)[128]; int n, cap; } name_set;
static int unique_name(name_set *ns, char *name, size_t cap) {
    char base[128];
    snprintf(base, sizeof base, "%s", name);
    for (int k = 1;; k++) {
        if (k > 1) snprintf(name, cap, "%.100s_%d", base, k);
        int taken = 0;
        for (int i = 0; i < ns->n && !taken; i++) taken = !strcmp(ns->names[i], name);
        if (taken) continue;
        if (ns->n == ns->cap) {
            int nc = ns->cap ? 2 * ns->cap : 16;
            void *p = strata_realloc(ns->names, (size_t)nc * sizeof *ns->names);
            if (!p) return -1;
            ns->names = p;
            ns->cap = nc;
        }
        snprintf(ns->names[ns->n++], 128, "%s", name);
        return 0;
    }
}

/* A USD prim name (an identifier: [A-Za-z_][A-Za-z0-9_]*). */
static void usd_name(char *out, size_t cap, const char *s) {
    size_t k = 0, o = 0;
    if (!((s[0] >= 'a' && s[0] <= 'z') || (s[0] >= 'A' && s[0] <= 'Z') || s[0] == '_') && cap > 1) out[o++] = '_';
    for (; s[k] && o + 1 < cap; k++) {
        char c = s[k];
        out[o++] = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ? c : '_';
    }
    out[o] = 0;
}

static void usd_floats(strata_strbuf *b, const char *decl, const float *v, size_t n, int comps, const char *interp) {
    strata_strbuf_printf(b, "        %s = [", decl);
    char buf[40];
    for (size_t i = 0; i < n; i++) {
        strata_strbuf_puts(b, i ? ", (" : "(");
        for (int k = 0; k < comps; k++) {
            if (k) strata_strbuf_puts(b, ", ");
            strata_strbuf_append(b, buf, (size_t)strata_format_float(buf, v[(size_t)comps * i + (size_t)k]));
        }
        strata_strbuf_puts(b, ")");
    }
    strata_strbuf_puts(b, "]");
    if (interp) strata_strbuf_printf(b, " (\n            interpolation = \"%s\"\n        )", interp);
    strata_strbuf_puts(b, "\n");
}

/* A mesh prim: faces, points, and normals / colours / st when present. */
static void usd_mesh(strata_strbuf *b, const char *name, const strata_geo *g) {
    strata_strbuf_printf(b, "    def Mesh \"%s\"\n    {\n", name);
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    strata_strbuf_puts(b, "        int[] faceVertexCounts = [");
    for (size_t f = 0; f < g->nfaces; f++) strata_strbuf_printf(b, "%s%u", f ? ", " : "", fs ? fs[f + 1] - fs[f] : 3u);
    strata_strbuf_puts(b, "]\n        int[] faceVertexIndices = [");
    for (size_t c = 0; c < g->ncorners; c++) strata_strbuf_printf(b, "%s%u", c ? ", " : "", cp[c]);
    strata_strbuf_puts(b, "]\n");
    usd_floats(b, "point3f[] points", strata_geo_P(g), g->npoints, 3, NULL);
    const strata_attr *N = strata_geo_find(g, STRATA_POINT, "N");
    if (N && N->type == STRATA_FLOAT && N->components == 3) usd_floats(b, "normal3f[] normals", N->data->data, g->npoints, 3, "vertex");
    const strata_attr *cd = strata_geo_find(g, STRATA_POINT, "Cd");
    if (cd && cd->type == STRATA_FLOAT && cd->components == 3)
        usd_floats(b, "color3f[] primvars:displayColor", cd->data->data, g->npoints, 3, "vertex");
    const strata_attr *uvp = strata_geo_find(g, STRATA_POINT, "uv"), *uvv = strata_geo_find(g, STRATA_VERTEX, "uv");
    if (uvp && uvp->type == STRATA_FLOAT && uvp->components == 2)
        usd_floats(b, "texCoord2f[] primvars:st", uvp->data->data, g->npoints, 2, "vertex");
    else if (uvv && uvv->type == STRATA_FLOAT && uvv->components == 2)
        usd_floats(b, "texCoord2f[] primvars:st", uvv->data->data, g->ncorners, 2, "faceVarying");
    strata_strbuf_puts(b, "        uniform token subdivisionScheme = \"none\"\n    }\n");
}

strata_status strata_write_usda(strata_context *ctx, const char *path, const strata_geo *terrain,
                                const strata_instance_table *t, const strata_geo *const *protos) {
    strata_status s = check_table(ctx, path, t, 200);
    if (s) return s;
    if (terrain && (terrain->kind != STRATA_MESH || strata_geo_has_nonfinite(terrain, 1)))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: the terrain must be a mesh without NaN or Inf", path);
    if (terrain && (s = strata_check_memory(ctx, path, (double)terrain->npoints * 120 + (double)terrain->ncorners * 12, NULL)))
        return s;
    strata_strbuf b;
    strata_strbuf_init(&b);
    /* USD's layer metadata: Y up, metres (FORMATS.md) */
    strata_strbuf_puts(&b, "#usda 1.0\n(\n    defaultPrim = \"World\"\n    metersPerUnit = 1\n    upAxis = \"Y\"\n"
                           "    doc = \"strata\"\n)\n\ndef Xform \"World\"\n{\n");
    if (terrain) usd_mesh(&b, "Terrain", terrain);
    name_set world = {NULL, 0, 0};
    char *used = strata_calloc((size_t)t->nassets ? (size_t)t->nassets : 1, 1);
    int *proto_index = strata_malloc(((size_t)t->nassets ? (size_t)t->nassets : 1) * sizeof(int));
    char (*proto_names)[128] = strata_malloc(((size_t)t->nassets ? (size_t)t->nassets : 1) * sizeof *proto_names);
    if (!used || !proto_index || !proto_names) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path); goto done; }
    if (terrain) { char tn[128] = "Terrain"; if (unique_name(&world, tn, sizeof tn)) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path); goto done; } }
    for (int r = 0; r < t->nrules; r++) {
        size_t count = 0;
        memset(used, 0, (size_t)t->nassets);
        for (size_t i = 0; i < t->n; i++) if (t->rule[i] == r) { count++; used[t->asset[i]] = 1; }
        if (!count) continue;
        char rn[128];
        usd_name(rn, sizeof rn, t->rules[r]);
        name_set protos_set = {NULL, 0, 0};
        if (unique_name(&world, rn, sizeof rn)) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path); goto done; }
        strata_strbuf_printf(&b, "\n    def PointInstancer \"%s\"\n    {\n        rel prototypes = [", rn);
        int np = 0;
        for (int a = 0; a < t->nassets; a++) {
            if (!used[a]) continue;
            usd_name(proto_names[a], sizeof proto_names[a], t->assets[a].name);
            if (unique_name(&protos_set, proto_names[a], sizeof proto_names[a])) {
                strata_free(protos_set.names);
                s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path);
                goto done;
            }
            strata_strbuf_printf(&b, "%s</World/%s/Protos/%s>", np ? ", " : "", rn, proto_names[a]);
            proto_index[a] = np++;
        }
        strata_free(protos_set.names);
        strata_strbuf_puts(&b, "]\n        int[] protoIndices = [");
        size_t k = 0;
        for (size_t i = 0; i < t->n; i++)
            if (t->rule[i] == r) strata_strbuf_printf(&b, "%s%d", k++ ? ", " : "", proto_index[t->asset[i]]);
        strata_strbuf_puts(&b, "]\n        point3f[] positions = [");
        char buf[40];
        k = 0;
        for (size_t i = 0; i < t->n; i++) {
            if (t->rule[i] != r) continue;
            strata_strbuf_puts(&b, k++ ? ", (" : "(");
            for (int c = 0; c < 3; c++) {
                if (c) strata_strbuf_puts(&b, ", ");
                strata_strbuf_append(&b, buf, (size_t)strata_format_float(buf, t->P[3 * i + c]));
            }
            strata_strbuf_puts(&b, ")");
        }
        /* quath: USD writes quaternions real part first, (w, x, y, z) */
        strata_strbuf_puts(&b, "]\n        quath[] orientations = [");
        k = 0;
        for (size_t i = 0; i < t->n; i++) {
            if (t->rule[i] != r) continue;
            const float *q = t->q + 4 * i;
            float wxyz[4] = {q[3], q[0], q[1], q[2]};
            strata_strbuf_puts(&b, k++ ? ", (" : "(");
            for (int c = 0; c < 4; c++) {
                if (c) strata_strbuf_puts(&b, ", ");
                strata_strbuf_append(&b, buf, (size_t)strata_format_float(buf, wxyz[c]));
            }
            strata_strbuf_puts(&b, ")");
        }
        strata_strbuf_puts(&b, "]\n        float3[] scales = [");
        k = 0;
        for (size_t i = 0; i < t->n; i++) {
            if (t->rule[i] != r) continue;
            int n = strata_format_float(buf, t->scale[i]);
            strata_strbuf_puts(&b, k++ ? ", (" : "(");
            for (int c = 0; c < 3; c++) { if (c) strata_strbuf_puts(&b, ", "); strata_strbuf_append(&b, buf, (size_t)n); }
            strata_strbuf_puts(&b, ")");
        }
        strata_strbuf_puts(&b, "]\n\n        def Scope \"Protos\"\n        {\n");
        for (int a = 0; a < t->nassets; a++) {
            if (!used[a]) continue;
            strata_strbuf_printf(&b, "            def Xform \"%s\"\n            {\n", proto_names[a]);
            if (protos && protos[a] && protos[a]->kind == STRATA_MESH && protos[a]->nfaces) {
                strata_strbuf b2;
                strata_strbuf_init(&b2);
                usd_mesh(&b2, "mesh", protos[a]);
                /* indent the prototype's mesh by three more levels */
                for (size_t c = 0; c < b2.len; c++) {
                    if (c == 0 || b2.data[c - 1] == '\n') strata_strbuf_puts(&b, "            ");
                    strata_strbuf_append(&b, b2.data + c, 1);
                }
                if (b2.failed) b.failed = 1;
                strata_strbuf_free(&b2);
            }
            strata_strbuf_puts(&b, "            }\n");
        }
        strata_strbuf_puts(&b, "        }\n    }\n");
    }
    strata_strbuf_puts(&b, "}\n");
    s = write_buffer(ctx, path, &b);
done:
    strata_free(world.names);
    strata_free(proto_names);
    strata_free(used);
    strata_free(proto_index);
    strata_strbuf_free(&b);
    return s;
}
