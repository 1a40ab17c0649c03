/* Stub implementation of ModelicaUtilities.h for the C tests (C99). */
#include "ModelicaUtilities.h"
#include "modelica_stub.h"

#include <stdio.h>
#include <stdlib.h>

static jmp_buf *stub_target;
static char stub_error[4096];
static long stub_errors, stub_messages;

void modelica_stub_arm(jmp_buf *target) { stub_target = target; }
const char *modelica_stub_error(void) { return stub_error; }
long modelica_stub_error_count(void) { return stub_errors; }
long modelica_stub_message_count(void) { return stub_messages; }

static void raise_error(void) MODELICA_NORETURNATTR;
static void raise_error(void)
{
    jmp_buf *target = stub_target;
    stub_errors++;
    if (!target) {
        fprintf(stderr, "ModelicaError (no jmp_buf armed): %s\n", stub_error);
        abort();
    }
    stub_target = NULL;
    longjmp(*target, 1);
}

void ModelicaMessage(const char *string)
{
    stub_messages++;
    fprintf(stderr, "ModelicaMessage: %s\n", string);
}

void ModelicaFormatMessage(const char *string, ...)
{
    va_list ap;
    stub_messages++;
    fputs("ModelicaMessage: ", stderr);
    va_start(ap, string);
    vfprintf(stderr, string, ap);
    va_end(ap);
    fputc('\n', stderr);
}

void ModelicaError(const char *string)
{
    snprintf(stub_error, sizeof stub_error, "%s", string);
    raise_error();
}

void ModelicaFormatError(const char *string, ...)
{
    va_list ap;
    va_start(ap, string);
    vsnprintf(stub_error, sizeof stub_error, string, ap);
    va_end(ap);
    raise_error();
}
