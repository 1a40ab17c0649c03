/*
 * ModelicaUtilities.h -- test stub of the Modelica tool's utility functions (the subset ptdyn
 * uses), declared as in the Modelica Standard Library header of the same name.  Inside a
 * Modelica tool the tool's own header and implementation are used instead; the declarations
 * are the same, so modelica/PtDyn/Resources/C-Sources/ptdyn_modelica.c compiles against either.
 *
 * The stub implementation (ModelicaUtilities.c beside this file) formats the message of
 * ModelicaError / ModelicaFormatError into a buffer and longjmps to a jmp_buf the test arms
 * (modelica_stub.h); unarmed, it prints the message and aborts.  Like the real functions,
 * they never return.
 */
#ifndef MODELICA_UTILITIES_H
#define MODELICA_UTILITIES_H

#include <stddef.h>
#include <stdarg.h>

#if defined(__GNUC__) || defined(__clang__)
#define MODELICA_NORETURNATTR __attribute__((noreturn))
#define MODELICA_FORMATATTR_PRINTF __attribute__((format(printf, 1, 2)))
#else
#define MODELICA_NORETURNATTR
#define MODELICA_FORMATATTR_PRINTF
#endif

#ifdef __cplusplus
extern "C" {
#endif

/** Output the message string (no format control). */
void ModelicaMessage(const char *string);
/** Output the message under printf-style format control. */
void ModelicaFormatMessage(const char *string, ...) MODELICA_FORMATATTR_PRINTF;
/** Output the error message string and terminate the current simulation step; does not return. */
void ModelicaError(const char *string) MODELICA_NORETURNATTR;
/** Output the error message under printf-style format control and terminate; does not return. */
void ModelicaFormatError(const char *string, ...) MODELICA_NORETURNATTR MODELICA_FORMATATTR_PRINTF;

#ifdef __cplusplus
}
#endif

#endif /* MODELICA_UTILITIES_H */
