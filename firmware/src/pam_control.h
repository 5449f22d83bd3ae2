/* The arithmetic of one control step of the Atmega328p seat controller.
 *
 * Two 10-bit ADC codes in (suspension displacement z and absolute body velocity, each a
 * 0-10 V sensor behind a 1:2 divider), two 12-bit DAC codes out (valve commands of muscle 1
 * and 2, 0-5 V DACs followed by a x2 amplifier). In between: the desired force of paper
 * Eq. 2-3, its split between the two pull-only muscles, the inverse muscle model (Eq. 4-5)
 * and the valve map (Eq. 6). See docs/firmware.md for every constant and its source.
 *
 * The same file builds for the AVR (avr-gcc, where float and double are IEEE binary32) and
 * for the host (unit tests against the Python twin, pamident.firmware.twin). Every value is
 * a float: the twin repeats the same operations in the same order in numpy float32.
 *
 * Build-time variant of the inverse model:
 *   PAM_INVERSE_EXPF   gain g(l) from expf() (the reconstructed Eq. 4-5, exponential model)
 *   PAM_INVERSE_TABLE  DAC code from the lookup table written by `pamident map -o table.h`
 */
#ifndef PAM_CONTROL_H
#define PAM_CONTROL_H

#include <stdint.h>

#if !defined(PAM_INVERSE_EXPF) && !defined(PAM_INVERSE_TABLE)
#error "define PAM_INVERSE_EXPF or PAM_INVERSE_TABLE"
#endif

/* Largest DAC code (12 bits). */
#define PAM_DAC_MAX 4095u

typedef struct {
    uint16_t dac1;  /* valve command of muscle 1 (pulls forward) */
    uint16_t dac2;  /* valve command of muscle 2 (pulls backward) */
} pam_out_t;

/* One control step: ADC codes (0..1023) of the z and velocity sensors -> DAC codes. */
pam_out_t pam_step(uint16_t adc_z, uint16_t adc_v);

/* DAC code of the set level (zero force demand: p0 through Eq. 6). */
uint16_t pam_set_level_code(void);

#endif /* PAM_CONTROL_H */
