/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Host helper of tests/mcu/run.sh:
 *   mcu_tool lab-line LAB.ini       the board's lab line for a lab file
 *   mcu_tool compare HOST.wav BOARD.raw MIN_S
 *       compares the host generator's 24-bit WAV with what the emulated
 *       board's DAC played (little-endian int32 frames of 2 channels,
 *       24-bit values): sample for sample over the common length (at
 *       least MIN_S seconds), the longer one's tail silent.  Prints the
 *       largest difference in LSBs of 24 bits and how many samples differ;
 *       exit 0 when it is at most 1 LSB.
 *   mcu_tool peak BOARD.raw LIMIT
 *       the largest |sample| the board played, full scale; exit 1 above
 *       LIMIT (no tolerance: the limiter clamps in float, the DAC's 24
 *       bits are floor(x 2^23), never above). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sndfile.h>

#include "dl_lab.h"
#include "dl_params.h"
#include "link.h"

static int lab_line(const char *path)
{
    dl_params p;
    dl_err err;
    dl_params_default(&p);
    if (dl_lab_load(path, &p, &err) != DL_OK) {
        fprintf(stderr, "mcu_tool: %s\n", err.msg);
        return 1;
    }
    char l[SHK_LINK_LINE_MAX + 1];
    if (!shk_link_lab_line(&p, l, sizeof l)) {
        fprintf(stderr, "mcu_tool: the lab line does not fit\n");
        return 1;
    }
    puts(l);
    return 0;
}

static int compare(const char *wav, const char *raw, double min_s)
{
    SF_INFO info;
    memset(&info, 0, sizeof info);
    SNDFILE *sf = sf_open(wav, SFM_READ, &info);
    if (!sf) {
        fprintf(stderr, "mcu_tool: %s: %s\n", wav, sf_strerror(NULL));
        return 1;
    }
    FILE *fp = fopen(raw, "rb");
    if (!fp) {
        perror(raw);
        sf_close(sf);
        return 1;
    }
    fseek(fp, 0, SEEK_END);
    long bytes = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    const long nb = bytes / 8, nh = (long)info.frames;
    const int ch = info.channels;
    int *h = malloc(sizeof *h * (size_t)(nh > 0 ? nh : 1) * (size_t)ch);
    int32_t *b = malloc(sizeof *b * (size_t)(nb > 0 ? nb : 1) * 2);
    if (!h || !b || sf_readf_int(sf, h, nh) != nh || fread(b, 8, (size_t)nb, fp) != (size_t)nb) {
        fprintf(stderr, "mcu_tool: cannot read %s or %s\n", wav, raw);
        return 1;
    }
    sf_close(sf);
    fclose(fp);
    const long n = nh < nb ? nh : nb;
    long diff = 0, first = -1, tail = 0;
    int32_t maxd = 0;
    double peak = 0.0;
    for (long i = 0; i < n; i++) {
        for (int c = 0; c < 2; c++) {
            /* libsndfile gives 24-bit samples in the top bits of an int */
            int32_t hv = c < ch ? h[i * ch + c] / 256 : 0;
            int32_t d = abs(hv - b[i * 2 + c]);
            peak = fmax(peak, fabs((double)hv));
            if (d) {
                diff++;
                if (first < 0)
                    first = i;
                if (d > maxd)
                    maxd = d;
            }
        }
    }
    for (long i = n; i < nh; i++)
        for (int c = 0; c < ch; c++)
            tail += h[i * ch + c] != 0;
    for (long i = n; i < nb; i++)
        tail += b[i * 2] != 0 || b[i * 2 + 1] != 0;
    printf("compared %ld frames (%.3f s; host %ld, board %ld), %d host channel(s), peak %.0f "
           "LSB: %ld samples differ, largest difference %d LSB of 24 bits%s; %ld nonzero "
           "samples in the longer tail\n",
           n, (double)n / info.samplerate, nh, nb, ch, peak, diff, maxd,
           diff ? "" : " (bit for bit)", tail);
    if (first >= 0)
        printf("first difference at frame %ld (%.6f s)\n", first, (double)first / info.samplerate);
    free(h);
    free(b);
    if ((double)n < min_s * info.samplerate || peak < 1000.0) {
        fprintf(stderr, "mcu_tool: too short or silent a comparison\n");
        return 1;
    }
    return maxd <= 1 && tail == 0 ? 0 : 1;
}

static int peak(const char *raw, double limit)
{
    FILE *fp = fopen(raw, "rb");
    if (!fp) {
        perror(raw);
        return 1;
    }
    int32_t v[512];
    size_t k;
    long n = 0;
    int32_t mx = 0;
    while ((k = fread(v, 4, 512, fp)) > 0)
        for (size_t i = 0; i < k; i++, n++)
            mx = abs(v[i]) > mx ? abs(v[i]) : mx;
    fclose(fp);
    printf("%ld samples, peak %.9g of full scale (limit %g)\n", n, mx / 8388608.0, limit);
    return n > 0 && mx / 8388608.0 <= limit ? 0 : 1;
}

int main(int argc, char **argv)
{
    if (argc == 4 && strcmp(argv[1], "peak") == 0)
        return peak(argv[2], atof(argv[3]));
    if (argc == 3 && strcmp(argv[1], "lab-line") == 0)
        return lab_line(argv[2]);
    if (argc == 5 && strcmp(argv[1], "compare") == 0)
        return compare(argv[2], argv[3], atof(argv[4]));
    fprintf(stderr, "usage: mcu_tool lab-line LAB.ini | compare HOST.wav BOARD.raw MIN_S | peak RAW LIMIT\n");
    return 2;
}
