/*
 * A formatting fmi2CallbackLogger for FMI 2.0 masters (fmi2-sys, feature "logger").
 *
 * fmi2CallbackLogger is C-variadic (printf-style), which stable Rust cannot
 * define, so this shim formats the message with vsnprintf and forwards the
 * plain text to Rust.
 *
 * componentEnvironment must point to a struct whose FIRST member is the
 * forwarding function (Rust: `fmi2_sys::logger::EnvHeader`, #[repr(C)]). Calling through that
 * pointer means this file references no Rust symbol, so link order never
 * matters.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*fmi2sys_forward_fn)(void *env, const char *instance_name, int status,
                                       const char *category, const char *message);

typedef struct {
    fmi2sys_forward_fn forward;
} fmi2sys_env_header;

void fmi2sys_logger(void *env, const char *instance_name, int status,
                             const char *category, const char *message, ...);

void fmi2sys_logger(void *env, const char *instance_name, int status,
                             const char *category, const char *message, ...) {
    va_list ap;
    int needed;
    char *text;

    if (env == NULL) {
        /* An FMU that lost our componentEnvironment: do not drop the line. */
        fprintf(stderr, "[fmi2 %s] %s: %s\n", category ? category : "",
                instance_name ? instance_name : "", message ? message : "");
        return;
    }
    fmi2sys_forward_fn forward = ((const fmi2sys_env_header *)env)->forward;
    if (message == NULL) {
        forward(env, instance_name, status, category, "");
        return;
    }

    /* Measure first, then allocate exactly, then format. */
    va_start(ap, message);
    needed = vsnprintf(NULL, 0, message, ap);
    va_end(ap);
    if (needed < 0) {
        /* Invalid format: keep the raw format string rather than nothing. */
        forward(env, instance_name, status, category, message);
        return;
    }
    text = (char *)malloc((size_t)needed + 1);
    if (text == NULL) {
        forward(env, instance_name, status, category, message);
        return;
    }
    va_start(ap, message);
    vsnprintf(text, (size_t)needed + 1, message, ap);
    va_end(ap);
    forward(env, instance_name, status, category, text);
    free(text);
}
