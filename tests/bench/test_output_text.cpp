// Text from plans and databases on its way into CSV, Markdown and the terminal (output_text.h).
// The expected cells are OWASP's "CSV Injection" rule applied by hand: a leading ' and quotes for
// a cell a spreadsheet would evaluate; the Markdown cases are rendered by cmark-gfm in
// tests/hostile/report_text.sh, which is the check that no link survives.
#include "nf/bench/output_text.h"

#include <gtest/gtest.h>

#include <string>

namespace nf::bench {
namespace {

TEST(CsvField, FormulasAreNeutralisedAsOwaspRecommends) {
  EXPECT_EQ(csvField("=HYPERLINK(\"http://e/\",\"x\")"), "\"'=HYPERLINK(\"\"http://e/\"\",\"\"x\"\")\"");
  EXPECT_EQ(csvField("+cmd|' /C calc'!A0"), "\"'+cmd|' /C calc'!A0\"");
  EXPECT_EQ(csvField("-2+3"), "\"'-2+3\"");
  EXPECT_EQ(csvField("@SUM(1+1)"), "\"'@SUM(1+1)\"");
  EXPECT_EQ(csvField("\t=1"), "\"'\t=1\"");
  EXPECT_EQ(csvField("\r=1"), "\"'\r=1\"");
  EXPECT_EQ(csvField("-"), "\"'-\"");
}

TEST(CsvField, NumbersAndPlainTextPassAsTheyAre) {
  // A serial "-42" or "+1.5e3" is a value to a spreadsheet, not a formula.
  EXPECT_EQ(csvField("-42"), "-42");
  EXPECT_EQ(csvField("+1.5e3"), "+1.5e3");
  EXPECT_EQ(csvField("-.5"), "-.5");
  EXPECT_EQ(csvField("SN-0042"), "SN-0042");
  EXPECT_EQ(csvField("a=b"), "a=b");  // only the first character makes a formula
  EXPECT_EQ(csvField("FOG \"3000\", rev B"), "\"FOG \"\"3000\"\", rev B\"");
  EXPECT_EQ(csvField(""), "");
  // Not numbers, though they start like one.
  EXPECT_EQ(csvField("-1e"), "\"'-1e\"");
  EXPECT_EQ(csvField("+."), "\"'+.\"");
}

TEST(CsvField, ControlCharactersOtherThanLineBreaksAndTabBecomeQuestionMarks) {
  EXPECT_EQ(csvField("a\x1b[31mb\a"), "a?[31mb?");
  EXPECT_EQ(csvField("csi\xc2\x9b"
                     "2J"),
            "csi?2J");
  EXPECT_EQ(csvField("two\nlines"), "\"two\nlines\"");
}

TEST(MarkdownText, NoLinkOrImageConstructSurvives) {
  EXPECT_EQ(markdownText("![x](http://e/x.png)"), "\\!\\[x\\]\\(http://e/x.png\\)");
  EXPECT_EQ(markdownText("[click](javascript:alert(1))"), "\\[click\\]\\(javascript:alert\\(1\\)\\)");
  EXPECT_EQ(markdownText("<javascript:alert(1)>"), "&lt;javascript:alert\\(1\\)&gt;");
  EXPECT_EQ(markdownText("&#91;x&#93;"), "&amp;\\#91;x&amp;\\#93;");
  EXPECT_EQ(markdownText("*a* _b_ `c` ~d~ a|b \\"), "\\*a\\* \\_b\\_ \\`c\\` \\~d\\~ a\\|b \\\\");
  // The address stays readable; the WORD JOINER (U+2060) after @ is invisible.
  EXPECT_EQ(markdownText("ops@lab.example"), "ops@\u2060lab.example");
}

TEST(MarkdownText, OrdinaryTextIsUnchanged) {
  EXPECT_EQ(markdownText("Unit under test: FOG-3000, rev B, serial SN-0042."),
            "Unit under test: FOG-3000, rev B, serial SN-0042.");
  EXPECT_EQ(markdownText("2026-12-24T10:00:00Z"), "2026-12-24T10:00:00Z");
  EXPECT_EQ(markdownText("a\nb\rc\x1b"), "a b c?");
}

TEST(TerminalText, ControlSequencesCannotReachTheTerminal) {
  EXPECT_EQ(terminalText("\x1b[2J\x1b]0;title\a"), "?[2J?]0;title?");
  EXPECT_EQ(terminalText("\xc2\x9b"
                         "31m"),
            "?31m");
  EXPECT_EQ(terminalText("del\x7f"), "del?");
  EXPECT_EQ(terminalText("line\nbreak\ttab"), "line?break?tab");
  // Printable UTF-8, C2 A0 (no-break space) included, is text.
  EXPECT_EQ(terminalText("\xc3\xa9 \xcf\x83 \xc2\xa0"), "\xc3\xa9 \xcf\x83 \xc2\xa0");
  EXPECT_EQ(findControlCharacter("ok \xc2\xa0"), std::string::npos);
  EXPECT_EQ(findControlCharacter("ab\xc2\x85"), 2u);
}

}  // namespace
}  // namespace nf::bench
