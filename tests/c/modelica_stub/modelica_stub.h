/* Test side of the ModelicaUtilities stub: arm a jmp_buf that ModelicaError /
 * ModelicaFormatError jump to, and read the last message.  Test-only global state. */
#ifndef MODELICA_STUB_H
#define MODELICA_STUB_H

#include <setjmp.h>

/** Where the next ModelicaError / ModelicaFormatError jumps (disarmed by the jump); NULL disarms. */
void modelica_stub_arm(jmp_buf *target);
/** Text of the last error (formatted, truncated to 4095 characters). */
const char *modelica_stub_error(void);
/** Number of errors raised so far. */
long modelica_stub_error_count(void);
/** Number of ModelicaMessage / ModelicaFormatMessage calls so far. */
long modelica_stub_message_count(void);

#endif /* MODELICA_STUB_H */
