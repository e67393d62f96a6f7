//! Arithmetic in o2ac cells: `pi`, `-pi/2`, `-(0.00475+0.009)`, `.001+.0025`.
//!
//! A recursive-descent parser over `+ - * /`, unary signs, parentheses, decimal numbers (with
//! exponents) and the constant `pi`. Anything else is an error that says where it stopped.

/// Evaluates an expression; the error names the offending position.
pub fn eval(text: &str) -> Result<f64, String> {
    let mut p = Parser {
        s: text.as_bytes(),
        i: 0,
    };
    let v = p.sum()?;
    p.skip_space();
    if p.i < p.s.len() {
        return Err(p.error("expected an operator or the end"));
    }
    if !v.is_finite() {
        return Err(format!("`{text}` is not a finite number"));
    }
    Ok(v)
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn error(&self, what: &str) -> String {
        let text = String::from_utf8_lossy(self.s);
        format!("`{text}`: {what} at character {}", self.i + 1)
    }

    fn skip_space(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_space();
        self.s.get(self.i).copied()
    }

    fn sum(&mut self) -> Result<f64, String> {
        let mut v = self.product()?;
        while let Some(op @ (b'+' | b'-')) = self.peek() {
            self.i += 1;
            let r = self.product()?;
            v = if op == b'+' { v + r } else { v - r };
        }
        Ok(v)
    }

    fn product(&mut self) -> Result<f64, String> {
        let mut v = self.unary()?;
        while let Some(op @ (b'*' | b'/')) = self.peek() {
            self.i += 1;
            let r = self.unary()?;
            v = if op == b'*' { v * r } else { v / r };
        }
        Ok(v)
    }

    fn unary(&mut self) -> Result<f64, String> {
        match self.peek() {
            Some(b'-') => {
                self.i += 1;
                Ok(-self.unary()?)
            }
            Some(b'+') => {
                self.i += 1;
                self.unary()
            }
            _ => self.atom(),
        }
    }

    fn atom(&mut self) -> Result<f64, String> {
        match self.peek() {
            Some(b'(') => {
                self.i += 1;
                let v = self.sum()?;
                if self.peek() != Some(b')') {
                    return Err(self.error("expected `)`"));
                }
                self.i += 1;
                Ok(v)
            }
            Some(c) if c.is_ascii_digit() || c == b'.' => self.number(),
            Some(c) if c.is_ascii_alphabetic() => {
                let start = self.i;
                while self.i < self.s.len() && self.s[self.i].is_ascii_alphanumeric() {
                    self.i += 1;
                }
                match &self.s[start..self.i] {
                    b"pi" => Ok(std::f64::consts::PI),
                    _ => {
                        self.i = start;
                        Err(self.error("unknown name (only `pi` is known)"))
                    }
                }
            }
            Some(_) => Err(self.error("expected a number, `pi` or `(`")),
            None => Err(self.error("expected a number, `pi` or `(`, found the end")),
        }
    }

    fn number(&mut self) -> Result<f64, String> {
        let start = self.i;
        let digits = |p: &mut Self| {
            while p.i < p.s.len() && p.s[p.i].is_ascii_digit() {
                p.i += 1;
            }
        };
        digits(self);
        if self.s.get(self.i) == Some(&b'.') {
            self.i += 1;
            digits(self);
        }
        if matches!(self.s.get(self.i), Some(b'e' | b'E')) {
            let mark = self.i;
            self.i += 1;
            if matches!(self.s.get(self.i), Some(b'+' | b'-')) {
                self.i += 1;
            }
            let before = self.i;
            digits(self);
            if self.i == before {
                self.i = mark;
            }
        }
        let text = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
        text.parse().map_err(|_| {
            self.i = start;
            self.error("malformed number")
        })
    }
}

#[cfg(test)]
mod tests {
    use super::eval;
    use std::f64::consts::PI;

    #[test]
    fn o2ac_cells() {
        assert_eq!(eval("0").unwrap(), 0.0);
        assert_eq!(eval(" pi ").unwrap(), PI);
        assert_eq!(eval("-pi/2").unwrap(), -PI / 2.0);
        assert!((eval("-(0.00475+0.009)").unwrap() + 0.01375).abs() < 1e-15);
        assert!((eval(".001+.0025").unwrap() - 0.0035).abs() < 1e-15);
        assert!((eval("-0.00475+0.001").unwrap() + 0.00375).abs() < 1e-15);
        assert_eq!(eval("2*3-4/2").unwrap(), 4.0);
        assert_eq!(eval("1e-3").unwrap(), 0.001);
        assert_eq!(eval("--1").unwrap(), 1.0);
    }

    #[test]
    fn errors_say_where() {
        assert!(eval("pi/").unwrap_err().contains("found the end"));
        assert!(eval("2 pi").unwrap_err().contains("character 3"));
        assert!(eval("tau").unwrap_err().contains("unknown name"));
        assert!(eval("(1+2").unwrap_err().contains("expected `)`"));
        assert!(eval("1/0").unwrap_err().contains("not a finite"));
        assert!(eval("").is_err());
    }
}
