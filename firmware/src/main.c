/* Atmega328p seat controller: timer-driven loop, two ADC readings, one control step, two
 * I2C DAC writes (docs/firmware.md).
 *
 * Timer1 in CTC mode at the CPU clock (prescaler 1) ticks at PAM_RATE_HZ; each tick starts
 * one step in the main loop:
 *   1. ADC channel 0 (z sensor) and 1 (velocity sensor), AVcc = 5 V reference, ADC clock
 *      F_CPU/128 = 125 kHz (within the 50-200 kHz the datasheet asks for full 10-bit
 *      resolution): 13 ADC clocks = 104 us per conversion;
 *   2. pam_step(): control law, inverse muscle model, valve map (pam_control.c);
 *   3. two MCP4725-type 12-bit DACs at I2C addresses 0x60 and 0x61, "fast write" (3 bytes
 *      each), TWI at 400 kHz.
 * Port B marks the phases for a scope or the simulator: PB0 high for the whole step, PB1
 * high during pam_step() only. A step still running at the next tick counts as an overrun.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <stdint.h>

#include "pam_control.h"
#include "pam_params.h"

#ifndef F_CPU
#error "F_CPU must be defined (Hz)"
#endif
#ifndef PAM_RATE_HZ
#error "PAM_RATE_HZ must be defined (Hz)"
#endif
#define TIMER_TOP ((F_CPU + PAM_RATE_HZ / 2) / PAM_RATE_HZ - 1)
#if TIMER_TOP > 65535 || TIMER_TOP < 100
#error "PAM_RATE_HZ out of range for Timer1 at prescaler 1"
#endif

#define TWI_HZ 400000UL
#define DAC1_ADDR 0x60u
#define DAC2_ADDR 0x61u
#define PIN_STEP PB0
#define PIN_COMPUTE PB1

static volatile uint8_t tick;
/* steps that did not finish before the next tick (inspect with a debugger) */
volatile uint16_t pam_overruns;

ISR(TIMER1_COMPA_vect)
{
    tick = 1;
}

static uint16_t adc_read(uint8_t channel)
{
    ADMUX = _BV(REFS0) | channel;  /* AVcc reference, right-adjusted result */
    ADCSRA |= _BV(ADSC);
    while (ADCSRA & _BV(ADSC))
        ;
    return ADC;  /* ADCL first, then ADCH: the compiler reads the pair in that order */
}

static void twi_wait(void)
{
    while (!(TWCR & _BV(TWINT)))
        ;
}

static void twi_byte(uint8_t b)
{
    TWDR = b;
    TWCR = _BV(TWINT) | _BV(TWEN);
    twi_wait();
}

/* MCP4725 fast write: address, then 0 0 PD1 PD0 D11..D8, then D7..D0 (PD = 00: on). */
static void dac_write(uint8_t addr, uint16_t code)
{
    TWCR = _BV(TWINT) | _BV(TWSTA) | _BV(TWEN);
    twi_wait();
    twi_byte((uint8_t)(addr << 1));
    twi_byte((uint8_t)((code >> 8) & 0x0Fu));
    twi_byte((uint8_t)(code & 0xFFu));
    TWCR = _BV(TWINT) | _BV(TWSTO) | _BV(TWEN);
    while (TWCR & _BV(TWSTO))
        ;
}

static void init(void)
{
    DDRB = _BV(PIN_STEP) | _BV(PIN_COMPUTE);
    PORTB = 0;
    /* ADC on, prescaler 128; one conversion to get the longer first one out of the way */
    ADCSRA = _BV(ADEN) | _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0);
    (void)adc_read(0);
    /* TWI master at TWI_HZ: SCL = F_CPU / (16 + 2 * TWBR), prescaler 1 */
    TWSR = 0;
    TWBR = (uint8_t)((F_CPU / TWI_HZ - 16) / 2);
    /* both valves at the set level before the first step */
    dac_write(DAC1_ADDR, pam_set_level_code());
    dac_write(DAC2_ADDR, pam_set_level_code());
    /* Timer1: CTC on OCR1A, prescaler 1, so TCNT1 counts CPU cycles within a period */
    OCR1A = TIMER_TOP;
    TCCR1A = 0;
    TCCR1B = _BV(WGM12) | _BV(CS10);
    TIMSK1 = _BV(OCIE1A);
    sei();
}

int main(void)
{
    init();
    for (;;) {
        uint16_t az, av;
        pam_out_t out;
        while (!tick)
            ;
        tick = 0;
        PORTB |= _BV(PIN_STEP);
        az = adc_read(0);
        av = adc_read(1);
        PORTB |= _BV(PIN_COMPUTE);
        out = pam_step(az, av);
        PORTB &= (uint8_t)~_BV(PIN_COMPUTE);
        dac_write(DAC1_ADDR, out.dac1);
        dac_write(DAC2_ADDR, out.dac2);
        PORTB &= (uint8_t)~_BV(PIN_STEP);
        if (tick)
            pam_overruns++;
    }
}
