/* Processor-in-the-loop harness: the seat controller board around the real firmware ELF,
 * run cycle by cycle in simavr (libsimavr).
 *
 *   pil_harness FIRMWARE.elf F_CPU_HZ
 *
 * stdin : one line per control step, "ADC_Z ADC_V" (10-bit codes of the two sensors).
 * stdout: one line per step,
 *         "DAC1 DAC2 T_TICK T_STEP_START T_COMPUTE_START T_COMPUTE_END T_STEP_END"
 *         with the DAC codes the firmware wrote over I2C during that step and CPU cycles
 *         (simavr's cycle counter): the Timer1 compare match that started the step, and
 *         each edge of the firmware's phase pins (PB0 high for the whole step, PB1 high
 *         around pam_step()).
 * An error prints one line "error: ..." on stderr and exits with status 1.
 *
 * What the harness plays:
 *  - the two sensors: before each step it sets the voltages of ADC0/ADC1 so that
 *    simavr's ADC (which converts mV * 1023 / Vref) returns exactly the requested code;
 *    the ADC's quantisation model, floor(V * 1024 / 5 V), lives with the plant in Python;
 *  - two MCP4725-type DACs at 0x60 and 0x61 on the TWI bus: they acknowledge, decode the
 *    3-byte "fast write" and record the 12-bit code.
 * Lines are answered as they come (stdout is flushed each step), so a plant simulated in
 * another process can close the loop through the pipes.
 * The conversion and transfer times are simavr's own: its ADC takes 13 ADC clocks per
 * conversion, its TWI 9 SCL periods per byte at the rate set by TWBR (docs/firmware.md).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "avr_adc.h"
#include "avr_ioport.h"
#include "avr_twi.h"
#include "sim_interrupts.h"
#include "sim_avr.h"
#include "sim_elf.h"

#define VREF_MV 5000u
#define DAC1_ADDR 0x60u
#define DAC2_ADDR 0x61u

static avr_t *avr;
static avr_irq_t *twi_in;

static struct {
    int active;
    uint8_t addr;
    int n;
    uint8_t b[4];
} txn;

static uint16_t dac_code[2];
static int dac_writes[2];
static avr_cycle_count_t t_step_start, t_comp_start, t_comp_end, t_step_end;
static avr_cycle_count_t t_tick;
static int step_done, in_step;
static const char *fail;

static void die(const char *msg)
{
    fprintf(stderr, "error: %s\n", msg);
    exit(1);
}

static void dac_commit(void)
{
    int k = txn.addr == DAC1_ADDR ? 0 : 1;
    if (txn.n != 2) {
        fail = "a DAC transfer did not have exactly 2 data bytes";
        return;
    }
    if (txn.b[0] & 0xF0u) {
        fail = "a DAC fast write had its command or power-down bits set";
        return;
    }
    dac_code[k] = (uint16_t)(((txn.b[0] & 0x0Fu) << 8) | txn.b[1]);
    dac_writes[k]++;
}

static void twi_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    avr_twi_msg_irq_t v;
    (void)irq;
    (void)param;
    v.u.v = value;
    if (v.u.twi.msg & TWI_COND_STOP) {
        if (txn.active)
            dac_commit();
        txn.active = 0;
    }
    if (v.u.twi.msg & TWI_COND_START) {
        uint8_t a = (uint8_t)(v.u.twi.addr >> 1);
        txn.active = 0;
        if ((a == DAC1_ADDR || a == DAC2_ADDR) && !(v.u.twi.addr & 1u)) {
            txn.active = 1;
            txn.addr = a;
            txn.n = 0;
            avr_raise_irq(twi_in, avr_twi_irq_msg(TWI_COND_ACK, v.u.twi.addr, 1));
        }
    }
    if (txn.active && (v.u.twi.msg & TWI_COND_WRITE)) {
        if (txn.n < 4)
            txn.b[txn.n] = v.u.twi.data;
        txn.n++;
        avr_raise_irq(twi_in, avr_twi_irq_msg(TWI_COND_ACK, txn.addr << 1, 1));
    }
}

static void pin_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    int pin = (int)(intptr_t)param;
    (void)irq;
    if (pin == 0) {
        if (value) {
            t_step_start = avr->cycle;
            in_step = 1;
            dac_writes[0] = dac_writes[1] = 0;
        } else if (in_step) {
            t_step_end = avr->cycle;
            in_step = 0;
            step_done = 1;
        }
    } else {
        if (value)
            t_comp_start = avr->cycle;
        else
            t_comp_end = avr->cycle;
    }
}

/* TIMER1_COMPA raised: the hardware tick that starts a step (vector 11 on the 328p) */
static void tick_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    if (value)
        t_tick = avr->cycle;
}

static uint32_t code_to_mv(unsigned code)
{
    /* smallest mV that simavr's (mV * 1023) / Vref maps onto `code` */
    return (uint32_t)((code * VREF_MV + 1022u) / 1023u);
}

int main(int argc, char **argv)
{
    elf_firmware_t fw;
    unsigned long f_cpu;
    char line[256];
    avr_irq_t *adc0, *adc1;
    avr_cycle_count_t period_limit;
    int saved_stdout;

    if (argc != 3)
        die("usage: pil_harness FIRMWARE.elf F_CPU_HZ");
    f_cpu = strtoul(argv[2], NULL, 10);
    if (f_cpu < 1000000ul || f_cpu > 32000000ul)
        die("F_CPU_HZ must be between 1 and 32 MHz");
    memset(&fw, 0, sizeof(fw));
    /* simavr announces the sections it loads on stdout: send that to stderr */
    fflush(stdout);
    saved_stdout = dup(1);
    dup2(2, 1);
    if (elf_read_firmware(argv[1], &fw) != 0)
        die("cannot read the firmware ELF");
    avr = avr_make_mcu_by_name("atmega328p");
    if (!avr)
        die("simavr has no atmega328p core");
    avr_init(avr);
    avr->log = LOG_ERROR;  /* keep stdout for the step lines */
    fw.frequency = (uint32_t)f_cpu;
    avr_load_firmware(avr, &fw);
    fflush(stdout);
    dup2(saved_stdout, 1);
    close(saved_stdout);
    avr->frequency = (uint32_t)f_cpu;
    avr->vcc = avr->avcc = avr->aref = VREF_MV;

    twi_in = avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT),
                            twi_hook, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 0), pin_hook,
                            (void *)(intptr_t)0);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 1), pin_hook,
                            (void *)(intptr_t)1);
    avr_irq_register_notify(avr_get_interrupt_irq(avr, 11), tick_hook, NULL);
    adc0 = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0);
    adc1 = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC1);
    /* no step may take more than 100 ms of simulated time (a hung firmware) */
    period_limit = (avr_cycle_count_t)(f_cpu / 10);

    while (fgets(line, sizeof line, stdin)) {
        unsigned cz, cv;
        avr_cycle_count_t deadline;
        if (sscanf(line, "%u %u", &cz, &cv) != 2 || cz > 1023u || cv > 1023u)
            die("each input line must hold two ADC codes 0..1023");
        avr_raise_irq(adc0, code_to_mv(cz));
        avr_raise_irq(adc1, code_to_mv(cv));
        step_done = 0;
        deadline = avr->cycle + period_limit;
        while (!step_done) {
            int state = avr_run(avr);
            if (state == cpu_Done || state == cpu_Crashed)
                die("the firmware stopped or crashed");
            if (avr->cycle > deadline)
                die("no control step finished within 100 ms of simulated time");
            if (fail)
                die(fail);
        }
        if (dac_writes[0] != 1 || dac_writes[1] != 1)
            die("a step did not write each DAC exactly once");
        printf("%u %u %llu %llu %llu %llu %llu\n", dac_code[0], dac_code[1],
               (unsigned long long)t_tick,
               (unsigned long long)t_step_start, (unsigned long long)t_comp_start,
               (unsigned long long)t_comp_end, (unsigned long long)t_step_end);
        fflush(stdout);
    }
    return 0;
}
