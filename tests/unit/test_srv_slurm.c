/* SPDX-License-Identifier: MIT */
/* test_srv_slurm.c: the Slurm side of executor slurm without a cluster: parsers of sbatch
 * --parsable, squeue, sacct and scontrol output (as Slurm 22.05 prints them), the state
 * classes, transient sbatch errors, sh quoting, the generated batch script (checked by sh -n
 * and by running it against a stand-in solver that records its argv), and the slurm_* config
 * keys with the defaults config/velumd.conf documents. The real cluster is
 * tests/api/test_slurm.sh. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "srv_config.h"
#include "srv_slurm.h"
#include "srv_util.h"
#include "unit.h"

TEST(parsable)
{
    char id[SRV_SLURM_ID_MAX];
    EXPECT(srv_slurm_parse_parsable("1234\n", id) == 0 && strcmp(id, "1234") == 0);
    EXPECT(srv_slurm_parse_parsable("77;cluster2\n", id) == 0 && strcmp(id, "77") == 0);
    EXPECT(srv_slurm_parse_parsable("\n\n42\n\n", id) == 0 && strcmp(id, "42") == 0);
    EXPECT(srv_slurm_parse_parsable("", id) != 0);
    EXPECT(srv_slurm_parse_parsable("Submitted batch job 5\n", id) != 0);
    EXPECT(srv_slurm_parse_parsable("12; rm -rf /\n", id) == 0 && strcmp(id, "12") == 0);
    EXPECT(srv_slurm_parse_parsable("1 2\n", id) != 0);
}

TEST(squeue_line)
{
    struct srv_slurm_active a;
    EXPECT(srv_slurm_parse_squeue_line("17|PENDING|Priority", &a) == 0);
    EXPECT(strcmp(a.jobid, "17") == 0 && strcmp(a.state, "PENDING") == 0 &&
           strcmp(a.reason, "Priority") == 0);
    EXPECT(srv_slurm_parse_squeue_line("18|RUNNING|None\r", &a) == 0);
    EXPECT(strcmp(a.reason, "None") == 0);
    EXPECT(srv_slurm_parse_squeue_line("19_3|RUNNING|None", &a) == 0);
    EXPECT(srv_slurm_parse_squeue_line("JOBID|STATE|REASON", &a) != 0);
    EXPECT(srv_slurm_parse_squeue_line("20|RUNNING", &a) != 0);
    EXPECT(srv_slurm_parse_squeue_line("21||None", &a) != 0);
}

TEST(sacct_and_scontrol)
{
    struct srv_slurm_info in;
    EXPECT(srv_slurm_parse_sacct("COMPLETED|0:0|node1\n", &in) == 0);
    EXPECT(strcmp(in.state, "COMPLETED") == 0 && in.has_exit && in.exit_code == 0 &&
           in.exit_signal == 0 && strcmp(in.nodes, "node1") == 0);
    EXPECT(strcmp(in.source, "sacct") == 0);
    EXPECT(srv_slurm_parse_sacct("CANCELLED by 0|0:15|node[1-2]\n", &in) == 0);
    EXPECT(strcmp(in.state, "CANCELLED") == 0 && in.exit_signal == 15 &&
           strcmp(in.reason, "by 0") == 0);
    EXPECT(srv_slurm_parse_sacct("FAILED|3:0|n7\nFAILED|3:0|n7\n", &in) == 0);
    EXPECT(in.exit_code == 3);
    EXPECT(srv_slurm_parse_sacct("", &in) != 0); /* no record */
    EXPECT(srv_slurm_parse_sacct("COMPLETED|x:y|n\n", &in) != 0);

    const char *sc = "JobId=4 JobName=velum-abc UserId=root(0) GroupId=root(0) MCS_label=N/A "
                     "Priority=1 Nice=0 Account=(null) QOS=(null) JobState=FAILED "
                     "Reason=NonZeroExitCode Dependency=(null) Requeue=1 Restarts=0 "
                     "BatchFlag=1 Reboot=0 ExitCode=3:0 RunTime=00:00:01 TimeLimit=00:07:00 "
                     "NodeList=vm BatchHost=vm NumNodes=1 NumCPUs=2 CPUs/Task=2 "
                     "WorkDir=/data/jobs/abc StdOut=/data/jobs/abc/stderr.txt\n";
    EXPECT(srv_slurm_parse_scontrol(sc, &in) == 0);
    EXPECT(strcmp(in.state, "FAILED") == 0 && strcmp(in.reason, "NonZeroExitCode") == 0);
    EXPECT(in.has_exit && in.exit_code == 3 && in.exit_signal == 0);
    EXPECT(strcmp(in.nodes, "vm") == 0 && strcmp(in.source, "scontrol") == 0);
    /* "OldJobState" must not be taken for JobState */
    EXPECT(srv_slurm_parse_scontrol("JobId=1 OldJobState=RUNNING JobState=TIMEOUT "
                                    "ExitCode=0:15\n",
                                    &in) == 0);
    EXPECT(strcmp(in.state, "TIMEOUT") == 0 && in.exit_signal == 15);
    EXPECT(srv_slurm_parse_scontrol("slurm_load_jobs error: Invalid job id specified\n",
                                    &in) != 0);
}

TEST(classes)
{
    EXPECT(srv_slurm_classify("PENDING") == SRV_SLURM_WAITING);
    EXPECT(srv_slurm_classify("REQUEUED") == SRV_SLURM_WAITING);
    EXPECT(srv_slurm_classify("SUSPENDED") == SRV_SLURM_WAITING);
    EXPECT(srv_slurm_classify("RUNNING") == SRV_SLURM_RUNNING);
    EXPECT(srv_slurm_classify("COMPLETING") == SRV_SLURM_RUNNING);
    static const char *ended[] = {"COMPLETED", "FAILED", "CANCELLED", "TIMEOUT",
                                  "OUT_OF_MEMORY", "NODE_FAIL", "BOOT_FAIL", "DEADLINE",
                                  "PREEMPTED"};
    for (size_t i = 0; i < sizeof ended / sizeof ended[0]; i++)
        EXPECT(srv_slurm_classify(ended[i]) == SRV_SLURM_ENDED);
    EXPECT(srv_slurm_classify("cancelled") == SRV_SLURM_UNKNOWN);
    EXPECT(srv_slurm_classify("") == SRV_SLURM_UNKNOWN);
}

TEST(transient)
{
    EXPECT(srv_slurm_transient("sbatch: error: Batch job submission failed: Unable to contact "
                               "slurm controller (connect failure)"));
    EXPECT(srv_slurm_transient("sbatch: error: Batch job submission failed: Socket timed out "
                               "on send/recv operation"));
    EXPECT(!srv_slurm_transient("sbatch: error: invalid partition specified: nosuch"));
    EXPECT(!srv_slurm_transient("sbatch: error: Batch job submission failed: Requested node "
                                "configuration is not available"));
}

TEST(quote)
{
    char b[64] = "";
    EXPECT(srv_slurm_quote("/a b/c", b, sizeof b) == 0 && strcmp(b, "'/a b/c'") == 0);
    b[0] = '\0';
    EXPECT(srv_slurm_quote("it's", b, sizeof b) == 0 && strcmp(b, "'it'\\''s'") == 0);
    b[0] = '\0';
    EXPECT(srv_slurm_quote("$(x)`y`\"", b, sizeof b) == 0 && strcmp(b, "'$(x)`y`\"'") == 0);
    b[0] = '\0';
    EXPECT(srv_slurm_quote("a\nb", b, sizeof b) != 0);
    char small[4] = "";
    EXPECT(srv_slurm_quote("abcd", small, sizeof small) != 0);
}

/* Runs the generated script with a stand-in solver that prints its argv, one per line. */
TEST(script)
{
    char tmpl[] = "/tmp/velum-slurm-unit.XXXXXX";
    char *base = mkdtemp(tmpl);
    EXPECT(base != NULL);
    if (base == NULL)
        return;
    char dir[512], solver[512], cmd[2048], argv_path[600], st_path[600];
    snprintf(dir, sizeof dir, "%s/it's $HOME `x`", base); /* quotes, $, backticks, blank */
    EXPECT(mkdir(dir, 0755) == 0);
    snprintf(solver, sizeof solver, "%s/fake solve", base);
    FILE *f = fopen(solver, "w");
    EXPECT(f != NULL);
    if (f == NULL)
        return;
    fprintf(f, "#!/bin/sh\nfor a in \"$@\"; do printf '%%s\\n' \"$a\"; done > argv.txt\n"
               "pwd >> argv.txt\nexit 3\n");
    fclose(f);
    chmod(solver, 0755);
    struct srv_slurm_job j = {"abcdefghijklmnopqrstuvwxyz", dir, solver, 2, 400, 1, 0};
    EXPECT(srv_slurm_write_script(&j) == 0);
    char script[600], qs[1400] = "";
    snprintf(script, sizeof script, "%s/slurm.sh", dir);
    EXPECT(srv_slurm_quote(script, qs, sizeof qs) == 0);
    snprintf(cmd, sizeof cmd, "sh -n %s", qs);
    EXPECT(system(cmd) == 0);
    snprintf(cmd, sizeof cmd, "cd / && sh %s >/dev/null 2>&1", qs);
    int rc = system(cmd);
    EXPECT(WIFEXITED(rc) && WEXITSTATUS(rc) == 3);
    snprintf(argv_path, sizeof argv_path, "%s/argv.txt", dir);
    char *text = NULL;
    size_t len = 0;
    EXPECT(srv_read_file(argv_path, 1 << 16, &text, &len, NULL) == VL_OK);
    char want[4096];
    snprintf(want, sizeof want,
             "%s/spec.json\n--out\n%s\n--progress-file\n%s/progress.jsonl\n--job-id\n"
             "abcdefghijklmnopqrstuvwxyz\n--threads\n2\n--quiet\n--resume\n%s\n",
             dir, dir, dir, dir);
    EXPECT(text != NULL && strcmp(text, want) == 0);
    if (text != NULL && strcmp(text, want) != 0)
        fprintf(stderr, "argv.txt:\n%s---\nexpected:\n%s", text, want);
    free(text);
    snprintf(st_path, sizeof st_path, "%s/exit_status", dir);
    EXPECT(srv_read_file(st_path, 64, &text, &len, NULL) == VL_OK && strcmp(text, "3\n") == 0);
    free(text);
    /* A newline in a path is refused: the script would not be one command per line. */
    char bad[600];
    snprintf(bad, sizeof bad, "%s/a\nb", base);
    struct srv_slurm_job jb = {"abcdefghijklmnopqrstuvwxyz", bad, solver, 1, 0, 1, 0};
    EXPECT(srv_slurm_write_script(&jb) != 0);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", base);
    EXPECT(system(cmd) == 0);
}

TEST(config_keys)
{
    struct srv_config c;
    srv_config_defaults(&c);
    EXPECT(c.slurm_max_jobs == 1000 && c.slurm_poll_interval == 5.0 &&
           c.slurm_command_timeout == 30.0 && c.slurm_time_margin == 300.0 &&
           c.slurm_mem == 0 && c.slurm_partition[0] == '\0');
    struct vl_error err = {0};
    const char *text = "executor = slurm\nslurm_partition = long\nslurm_account = proj7\n"
                       "slurm_mem = 8G\nslurm_max_jobs = 50\nslurm_poll_interval = 2s\n"
                       "slurm_command_timeout = 1m\nslurm_time_margin = 0\n"
                       "slurm_sbatch_args = --constraint=ib --qos=normal\n"
                       "slurm_bin = /opt/slurm/bin\nslurm_conf = /etc/slurm/slurm.conf\n";
    EXPECT(srv_config_parse_text(&c, text, "t.conf", &err) == VL_OK);
    EXPECT(c.executor == SRV_EXEC_SLURM && strcmp(c.slurm_partition, "long") == 0 &&
           strcmp(c.slurm_account, "proj7") == 0 && c.slurm_mem == (8ull << 30) &&
           c.slurm_max_jobs == 50 && c.slurm_poll_interval == 2.0 &&
           c.slurm_command_timeout == 60.0 && c.slurm_time_margin == 0 &&
           strcmp(c.slurm_sbatch_args, "--constraint=ib --qos=normal") == 0 &&
           strcmp(c.slurm_bin, "/opt/slurm/bin") == 0 &&
           strcmp(c.slurm_conf, "/etc/slurm/slurm.conf") == 0);
    EXPECT(srv_config_set(&c, "slurm_partition", "a,b", &err) == VL_ESPEC);
    EXPECT(srv_config_set(&c, "slurm_max_jobs", "0", &err) == VL_ESPEC);
    EXPECT(srv_config_set(&c, "slurm_poll_interval", "0.01", &err) == VL_ESPEC);
    EXPECT(srv_config_set(&c, "slurm_mem", "-1", &err) == VL_ESPEC);

    /* Every "# slurm_... = value" line of the shipped file, uncommented, gives the defaults. */
    char *conf = NULL;
    size_t len = 0;
    EXPECT(srv_read_file("config/velumd.conf", 1 << 20, &conf, &len, NULL) == VL_OK);
    struct srv_config d, e;
    srv_config_defaults(&d);
    srv_config_defaults(&e);
    int seen = 0;
    for (char *line = conf ? strtok(conf, "\n") : NULL; line != NULL; line = strtok(NULL, "\n")) {
        if (strncmp(line, "# slurm_", 8) != 0 || strchr(line, '=') == NULL)
            continue;
        EXPECT(srv_config_parse_text(&d, line + 2, "velumd.conf", &err) == VL_OK);
        seen++;
    }
    free(conf);
    EXPECT(seen >= 10);
    EXPECT(memcmp(&d, &e, sizeof d) == 0);
}

int main(void)
{
    RUN(parsable);
    RUN(squeue_line);
    RUN(sacct_and_scontrol);
    RUN(classes);
    RUN(transient);
    RUN(quote);
    RUN(script);
    RUN(config_keys);
    UNIT_END();
}
