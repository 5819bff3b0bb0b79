/* SPDX-License-Identifier: MIT */
/* srv_fault.h: velumd's fault injection for tests (velum/fault.h), as velum-solve's:
 * VELUM_FAULT=SITE:K fails the K-th call at SITE and every later one (sqlite_step:3, alloc:40);
 * VELUM_FAULT_COUNTS=PATH writes a "SITE CALLS" line for every site to PATH at exit. Both
 * variables are taken out of the environment, so the workers velumd starts run unarmed. */
#ifndef VELUM_SRV_FAULT_H
#define VELUM_SRV_FAULT_H

/* Reads the variables; call first in main, before any thread starts. Returns 0, or -1 (message
 * on stderr) when VELUM_FAULT is not SITE:K. */
int srv_fault_from_env(void);

#endif
