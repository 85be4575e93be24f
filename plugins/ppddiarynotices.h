/* What ppddiarysink tells the bus of its diary: storage failures as
 * warnings (the writer tells one per run of failures; what is not written
 * is kept and retried, lib/ppd/diary/writer.hpp), a file that is not a
 * diary as an error, and what a drive's end could not save.
 * SPDX-License-Identifier: LGPL-2.1-or-later */
#pragma once

#include "ppd/diary/writer.hpp"

#include <gst/gst.h>

#include <string>

void ppd_diary_storage_failed (GstElement * sink, const std::string & location,
    ppd::diary::DiaryError::Kind kind, const char *what, const char *doing);

/* Someone else's file, damaged or newer: an error, the file unchanged. */
void ppd_diary_refused (GstElement * sink, const std::string & location, const char *why);

/* From the writer's thread (or, for a bound hit, the streaming thread). */
void ppd_diary_writer_notice (GstElement * sink, const std::string & location,
    const ppd::diary::WriterNotice & n);

/* EOS waited `timeout` seconds and the diary has not taken the drive's end. */
void ppd_diary_end_late (GstElement * sink, const std::string & location, double timeout,
    const ppd::diary::WriterCounts & c);

/* The writer has finished: what it never wrote. */
void ppd_diary_unsaved (GstElement * sink, const std::string & location,
    const ppd::diary::WriterCounts & c);
