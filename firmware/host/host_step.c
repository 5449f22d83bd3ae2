/* Host build of the control step, for unit tests against the Python twin.
 *
 * Reads pairs of little-endian uint16 ADC codes (z, velocity) from stdin until EOF and
 * writes the pair of DAC codes (muscle 1, muscle 2) of each step to stdout, same format.
 * Built with -DPAM_HOST_CR_EXPF the expf variant uses a correctly rounded expf, which is
 * what the twin computes (the AVR build uses avr-libc's expf instead).
 */
#include <stdio.h>
#include <stdint.h>

#include "pam_control.h"

int main(void)
{
    uint16_t in[2 * 4096], out[2 * 4096];
    size_t n;
    while ((n = fread(in, 2 * sizeof(uint16_t), 4096, stdin)) > 0) {
        size_t i;
        for (i = 0; i < n; i++) {
            pam_out_t o = pam_step(in[2 * i], in[2 * i + 1]);
            out[2 * i] = o.dac1;
            out[2 * i + 1] = o.dac2;
        }
        if (fwrite(out, 2 * sizeof(uint16_t), n, stdout) != n)
            return 1;
    }
    return ferror(stdin) ? 1 : 0;
}
