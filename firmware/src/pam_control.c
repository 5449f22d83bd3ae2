/* The arithmetic of one control step; see pam_control.h and docs/firmware.md. */
#include "pam_control.h"
#include "pam_params.h"

#if defined(PAM_INVERSE_EXPF)
#include <math.h>
/* The host unit tests swap the C library's expf for a correctly rounded one (PAM_EXPF),
 * so that the host build and the twin agree bit for bit; on the AVR it is avr-libc's. */
#if defined(PAM_HOST_CR_EXPF)
static float pam_expf_cr(float x) { return (float)exp((double)x); }
#define PAM_EXPF pam_expf_cr
#else
#define PAM_EXPF expf
#endif
#else
#include "pam_table.h"
#endif

/* Valve code for an absolute pressure p [Pa]: Eq. 6 (u = p/km) and the DAC scaling
 * (u = amp * code * LSB) folded into one factor, rounded to the nearest code. */
static uint16_t code_from_pressure(float p)
{
    float c = p * PAM_CODE_PER_PA + 0.5f;
    if (c >= (float)PAM_DAC_MAX)
        return PAM_DAC_MAX;
    if (c <= 0.0f)
        return 0u;
    return (uint16_t)c;  /* truncation of a positive value: the +0.5 makes it round */
}

uint16_t pam_set_level_code(void)
{
    return code_from_pressure(PAM_P0_PA);
}

#if defined(PAM_INVERSE_EXPF)
/* Absolute pressure [Pa] that makes one muscle of length l [m] pull with force f > 0 [N]:
 * p = p0 + f/g(l), g(l) = G * (exp((l - l_min)/nu) - 1), clipped to [p0, p_max]; at or
 * below the maximum contraction (g <= 0) the muscle cannot pull: command p_max. */
static float pressure_for(float f, float l)
{
    float g = PAM_GAIN_PA * (PAM_EXPF((l - PAM_L_MIN_M) * PAM_INV_NU_PER_M) - 1.0f);
    float p;
    if (!(g > 0.0f))
        return PAM_P_MAX_PA;
    p = PAM_P0_PA + f / g;
    if (p > PAM_P_MAX_PA)
        p = PAM_P_MAX_PA;
    return p;
}

/* muscle 1 (pulls forward) is at l_c - z, muscle 2 at l_c + z; l_c = l_m0*(1 - e0) is the
 * length of each muscle with the seat centred, the mounting folded into PAM_L_C_M */
#define MUSCLE1(f, z) code_from_pressure(pressure_for((f), PAM_L_C_M - (z)))
#define MUSCLE2(f, z) code_from_pressure(pressure_for((f), PAM_L_C_M + (z)))
#else
/* The table holds the valve code for a demanded tension at a displacement in mm. */
#define MUSCLE1(f, z) pam_map_lookup(pam_map_muscle1, (f), (z) * 1000.0f)
#define MUSCLE2(f, z) pam_map_lookup(pam_map_muscle2, (f), (z) * 1000.0f)
#endif

pam_out_t pam_step(uint16_t adc_z, uint16_t adc_v)
{
    pam_out_t out;
    /* readings back to SI: the code is floor(V_adc/LSB), the sensor maps its range onto
     * 0-10 V, the divider halves it (docs/firmware.md, "Input chain") */
    float z = PAM_Z_LO_M + (float)adc_z * PAM_Z_PER_CODE_M;
    float v = PAM_V_LO_MPS + (float)adc_v * PAM_V_PER_CODE_MPS;
    /* desired force, paper Eq. 2-3; only one muscle pulls, the other stays at the set level */
    float f = PAM_MINUS_KA1 * v - PAM_KA2 * z;
    uint16_t set = pam_set_level_code();
    if (f > 0.0f) {
        out.dac1 = MUSCLE1(f, z);
        out.dac2 = set;
    } else if (f < 0.0f) {
        out.dac1 = set;
        out.dac2 = MUSCLE2(-f, z);
    } else {
        out.dac1 = set;
        out.dac2 = set;
    }
    return out;
}
